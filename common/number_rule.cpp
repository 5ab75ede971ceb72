#include "common/number_rule.h"

#include <cmath>

#include "common/number_text.h"

namespace tvac {

std::string Range::text() const {
  std::string s = std::string("in ") + (min_open ? "(" : "[") + shortText(min) + ", " +
                  shortText(max) + (max_open ? ")" : "]");
  if (!unit.empty()) s += " " + std::string(unit);
  return s;
}

std::string Range::complaint(double v) const {
  if (!std::isfinite(v)) return "must be a finite number " + text() + ", got " + shortText(v);
  return "is " + shortText(v) + (unit.empty() ? "" : " " + std::string(unit)) + "; must be " +
         text();
}

}  // namespace tvac
