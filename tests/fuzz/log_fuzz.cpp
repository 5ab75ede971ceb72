// libFuzzer target for tvac-log/1 sample logs, read from memory: rows (the time finite and
// increasing) or an InputError naming the line; nothing else.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "analysis/log_csv.h"
#include "common/input_error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  std::FILE* f = fmemopen(const_cast<std::uint8_t*>(data), size, "rb");
  if (!f) return 0;
  try {
    tvac::analysis::LogReader reader(f, "fuzz.csv", 4);
    tvac::analysis::LogRow row;
    double last = -INFINITY;
    while (reader.next(row)) {
      if (!std::isfinite(row.t_s) || !(row.t_s > last) || row.segment < 0) __builtin_trap();
      last = row.t_s;
    }
  } catch (const tvac::InputError&) {
  }
  return 0;
}
