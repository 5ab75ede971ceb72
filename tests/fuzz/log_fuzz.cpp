// libFuzzer target for tvac-log/1 sample logs, read from memory: rows (the time finite and
// increasing, stamps off a grid and exact repeats allowed, the repeats counted, never returned)
// or an InputError naming the line; nothing else.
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
    std::size_t rows = 0;
    while (reader.next(row)) {
      if (!std::isfinite(row.t_s) || !(row.t_s > last) || row.segment < 0) __builtin_trap();
      last = row.t_s;
      ++rows;
    }
    // Every repeat dropped is a line read: never more than the lines.
    if (rows + reader.repeatedRows() > static_cast<std::size_t>(reader.line())) __builtin_trap();
  } catch (const tvac::InputError&) {
  }
  return 0;
}
