#pragma once
/// A run's aligned samples as CSV (tvac-export/1; columns and units in docs/record.md).

#include <cstdint>
#include <string>

#include "record/reader.h"

namespace tvac::record {

/// Writes run `run_id` to `out_path`; returns the number of rows. Throws InputError naming the
/// database or the output file.
std::size_t exportRunCsv(const RecordReader& record, std::int64_t run_id,
                         const std::string& out_path);

}  // namespace tvac::record
