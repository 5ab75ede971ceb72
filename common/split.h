#pragma once
/// Splits text at every `by`, keeping empty pieces ("a,,b" is three): the fields of a delimited
/// line, as views into it. Header-only.

#include <string_view>
#include <vector>

namespace tvac {

inline std::vector<std::string_view> splitView(std::string_view s, std::string_view by) {
  std::vector<std::string_view> out;
  std::size_t pos = 0;
  for (;;) {
    const auto at = s.find(by, pos);
    if (at == std::string_view::npos) {
      out.push_back(s.substr(pos));
      return out;
    }
    out.push_back(s.substr(pos, at - pos));
    pos = at + by.size();
  }
}

}  // namespace tvac
