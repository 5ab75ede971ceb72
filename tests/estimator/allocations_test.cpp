// No heap allocation in an estimator's step once its discrete models are built (issue #31):
// malloc is interposed in this test program (its own executable, so that no other test counts
// through it) and counted over steps whose step lengths and pressures the filter has seen.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstddef>
#include <random>

#include "estimator/estimator.h"
#include "estimator/registry.h"

// Under AddressSanitizer malloc is the sanitizer's: nothing to interpose, the test skips.
#if defined(__SANITIZE_ADDRESS__)
#define TVAC_COUNTS_ALLOCATIONS 0
#else
#define TVAC_COUNTS_ALLOCATIONS 1
#endif

#if TVAC_COUNTS_ALLOCATIONS
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);

#endif

namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
}  // namespace

#if TVAC_COUNTS_ALLOCATIONS
extern "C" void* malloc(std::size_t n) {
  if (counting.load(std::memory_order_relaxed)) ++allocations;
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t size) {
  if (counting.load(std::memory_order_relaxed)) ++allocations;
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, std::size_t n) {
  if (counting.load(std::memory_order_relaxed)) ++allocations;
  return __libc_realloc(p, n);
}
#endif

namespace tvac::estimator {
namespace {

/// Allocations in the steps of a flight at 1 s (with a 2 s step now and then), after the same
/// flight once to build the models. A step that raised an event (its text is a string) is left
/// out; the steps counted are most of them.
long allocationsPerFlight(const EstimatorSettings& settings) {
  const auto est = makeEstimator(settings, ThermalModel::paperTable3(), 1.0);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.1);
  Eigen::VectorXd y(4);
  long total = 0, counted = 0;
  auto flight = [&](bool count) {
    for (int k = 0; k < 1500; ++k) {
      const double t = k;
      const double air = 20.0 - 60.0 * std::min(1.0, t / 1000.0);
      const double p = 100.0 - 80.0 * std::min(1.0, t / 1000.0);
      for (int i = 0; i < 4; ++i) y[i] = air + (3 - i) + 8.0 * std::exp(-t / 600.0) + noise(rng);
      allocations = 0;
      counting = count;
      est->stepAfter(k % 97 == 5 ? 2.0 : 1.0, (k / 200) % 2 ? 1.5 : 0.0, y, p);
      (void)est->sd();
      counting = false;
      const long made = allocations.load();
      if (est->takeFlags().empty() && count) {
        total += made;
        ++counted;
      }
    }
  };
  flight(false);
  flight(true);
  EXPECT_GT(counted, 1200);
  return total;
}

TEST(Allocations, NoEstimatorStepAllocatesOnceItsModelsAreBuilt) {
  if (!TVAC_COUNTS_ALLOCATIONS) GTEST_SKIP() << "malloc is the sanitizer's";
  for (const auto& kind : estimatorKinds()) {
    if (!kind.live) continue;  // the smoother keeps the whole flight by design
    SCOPED_TRACE(kind.name);
    EstimatorSettings s;
    s.name = kind.name;
    if (kind.name == "kalman") s.kalman.gate_sd = 0.0;  // a gated reading's event is a string
    EXPECT_EQ(allocationsPerFlight(s), 0);
    if (kind.name == "kalman") {
      s.kalman.manoeuvre_rate_noise_k2_per_s3 = 0.0;  // one mode
      EXPECT_EQ(allocationsPerFlight(s), 0);
      s.kalman.heater_efficiency_noise_per_s = 1e-4;  // nine states
      EXPECT_EQ(allocationsPerFlight(s), 0);
    }
  }
}

TEST(Allocations, TheCounterCountsAnAllocation) {
  if (!TVAC_COUNTS_ALLOCATIONS) GTEST_SKIP() << "malloc is the sanitizer's";
  allocations = 0;
  counting = true;
  auto* v = new std::vector<double>(100);
  counting = false;
  delete v;
  EXPECT_GE(allocations.load(), 2);
}

}  // namespace
}  // namespace tvac::estimator
