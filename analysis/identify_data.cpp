#include "analysis/identify_data.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "analysis/log_csv.h"
#include "analysis/record_io.h"
#include "common/input_error.h"

namespace tvac::analysis {

namespace {

constexpr std::size_t kMaxBridgedSamples = 30;

void bridgeReferenceGaps(estimator::IdentificationRun& r) {
  auto& t4 = r.t4_c;
  while (!t4.empty() && !std::isfinite(t4.back())) {  // the run ended without a reference
    t4.pop_back();
    r.node_c.pop_back();
    r.heater_w.pop_back();
    r.pressure_kpa.pop_back();
  }
  for (std::size_t k = 1; k < t4.size(); ++k) {
    if (std::isfinite(t4[k])) continue;
    std::size_t end = k;
    while (end < t4.size() && !std::isfinite(t4[end])) ++end;
    if (end - k <= kMaxBridgedSamples && end < t4.size() && std::isfinite(t4[k - 1])) {
      for (std::size_t j = k; j < end; ++j) {
        const double a = static_cast<double>(j - k + 1) / static_cast<double>(end - k + 1);
        t4[j] = t4[k - 1] + a * (t4[end] - t4[k - 1]);
      }
      r.bridged_references += end - k;
    }
    k = end;
  }
}

}  // namespace

/// A log (tvac-log CSV) or one run of a campaign record as identification data.
estimator::IdentificationRun identificationRun(const std::string& source, long run_id, int nodes) {
  estimator::IdentificationRun r;
  if (run_id > 0) {
    const auto s = loadRunSeries(source, run_id);
    r.name = source + " run " + std::to_string(run_id);
    std::vector<double> dt;
    for (std::size_t k = 0; k < s.t.size(); ++k) {
      // Samples before the first reference reading are left out; a gap later would break the even
      // spacing the fit needs, so it is kept and refused by name.
      if (r.node_c.empty() && !std::isfinite(s.reference[k])) continue;
      Eigen::VectorXd y(nodes);
      for (int i = 0; i < nodes; ++i) y[i] = s.nodes[static_cast<std::size_t>(i)][k];
      if (!r.node_c.empty()) dt.push_back(s.t[k] - s.t[k - 1]);
      r.node_c.push_back(y);
      r.heater_w.push_back(s.heater[k]);
      r.t4_c.push_back(s.reference[k]);
      r.pressure_kpa.push_back(s.pressure[k]);
    }
    // A reference missing for up to 30 samples (a reading that was not fresh when a late burst
    // of frames arrived: at --speed 400 a 30 ms stall of the bench is 13 samples) is bridged
    // linearly; longer gaps stay and are refused by name, as are
    // missing references at the end (they are dropped).
    bridgeReferenceGaps(r);
    // Frames arrive on the payload's clock; the bench stamps their arrival. The median spacing is
    // the payload's period.
    std::sort(dt.begin(), dt.end());
    r.period_s = dt.empty() ? 1.0 : dt[dt.size() / 2];
    return r;
  }
  LogReader reader(source, nodes);
  r.name = source;
  LogRow row;
  double first = 0.0, last = 0.0;
  while (reader.next(row)) {
    if (r.node_c.empty()) first = row.t_s;
    last = row.t_s;
    r.node_c.push_back(Eigen::Map<const Eigen::VectorXd>(row.node_c.data(), nodes));
    r.heater_w.push_back(row.heater_w);
    r.t4_c.push_back(row.reference_c);
    r.pressure_kpa.push_back(row.pressure_kpa);
  }
  r.period_s =
      r.node_c.size() > 1 ? (last - first) / static_cast<double>(r.node_c.size() - 1) : 1.0;
  bridgeReferenceGaps(r);
  return r;
}

/// "LOG", "CAMPAIGN.db" (every run) or "CAMPAIGN.db:3" (run 3).
std::vector<estimator::IdentificationRun> identificationRuns(const std::string& spec, int nodes) {
  std::string path = spec;
  long run = 0;
  if (auto colon = spec.rfind(':'); colon != std::string::npos && spec.ends_with(".db") == false &&
                                    spec.substr(0, colon).ends_with(".db")) {
    path = spec.substr(0, colon);
    run = std::atol(spec.c_str() + colon + 1);
    if (run <= 0) throw RunSpecError("'" + spec + "': the run after ':' is a run id (1, 2, ...)");
  }
  if (!std::filesystem::exists(path)) throw InputError(path, 0, "", "no such log or record");
  std::vector<estimator::IdentificationRun> out;
  if (!path.ends_with(".db")) {
    out.push_back(identificationRun(path, 0, nodes));
  } else if (run > 0) {
    out.push_back(identificationRun(path, run, nodes));
  } else {
    for (long id : recordedRuns(path)) out.push_back(identificationRun(path, id, nodes));
  }
  return out;
}

}  // namespace tvac::analysis
