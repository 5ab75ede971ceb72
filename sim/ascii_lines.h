#pragma once
/// What the ASCII simulators share: number formatting, trimming, and splitting host bytes into
/// lines on CR or LF (each simulator's own file has its protocol).

#include <cctype>
#include <cstdio>
#include <string>
#include <string_view>

namespace tvac::sim::ascii {

inline std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

inline std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ')) s.pop_back();
  while (!s.empty() && s.front() == ' ') s.erase(s.begin());
  return s;
}

inline std::string upper(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

/// Splits incoming bytes into lines on CR or LF (or both), keeping a partial line.
class Lines {
 public:
  template <typename F>
  void feed(std::string_view in, F&& on_line) {
    for (char c : in) {
      if (c == '\r' || c == '\n') {
        if (!buf_.empty()) on_line(std::string(buf_));
        buf_.clear();
      } else if (buf_.size() < 256) {
        buf_.push_back(c);
      }
    }
  }
  void clear() { buf_.clear(); }

 private:
  std::string buf_;
};

}  // namespace tvac::sim::ascii
