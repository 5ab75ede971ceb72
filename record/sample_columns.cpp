#include "record/sample_columns.h"

namespace tvac::record {

std::string sampleColumnList(int schema) {
  std::string out;
  for (const auto& c : sampleColumns()) {
    if (!out.empty()) out += ", ";
    out += schema > 0 && c.since_schema > schema ? std::string("NULL") : std::string(c.name);
  }
  return out;
}

}  // namespace tvac::record
