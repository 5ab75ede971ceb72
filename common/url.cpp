#include "common/url.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <regex>

namespace tvac {

std::optional<Url> parseUrl(const std::string& text) {
  Url u;
  const auto scheme_end = text.find("://");
  if (scheme_end == std::string::npos || scheme_end == 0) return std::nullopt;
  u.scheme = text.substr(0, scheme_end);
  std::string rest = text.substr(scheme_end + 3);
  if (const auto q = rest.find('?'); q != std::string::npos) {
    u.query = rest.substr(q + 1);
    rest.resize(q);
  }
  if (const auto slash = rest.find('/'); slash != std::string::npos) {
    u.path = rest.substr(slash + 1);
    rest.resize(slash);
  }
  if (const auto at = rest.rfind('@'); at != std::string::npos) {
    const std::string info = rest.substr(0, at);
    rest = rest.substr(at + 1);
    if (const auto colon = info.find(':'); colon != std::string::npos) {
      u.user = info.substr(0, colon);
      u.password = info.substr(colon + 1);
      u.has_password = true;
    } else {
      u.user = info;
    }
  }
  // [v6]:port or host:port
  std::string port;
  if (!rest.empty() && rest.front() == '[') {
    const auto close = rest.find(']');
    if (close == std::string::npos) return std::nullopt;
    u.host = rest.substr(1, close - 1);
    if (close + 1 < rest.size()) {
      if (rest[close + 1] != ':') return std::nullopt;
      port = rest.substr(close + 2);
    }
  } else if (const auto colon = rest.rfind(':'); colon != std::string::npos) {
    u.host = rest.substr(0, colon);
    port = rest.substr(colon + 1);
  } else {
    u.host = rest;
  }
  if (u.host.empty()) return std::nullopt;
  if (!port.empty() || rest.find(':') != std::string::npos) {
    int p = 0;
    const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), p);
    if (ec != std::errc() || end != port.data() + port.size() || p < 1 || p > 65535)
      return std::nullopt;
    u.port = p;
  }
  return u;
}

std::string redactedUrl(const std::string& text) {
  // userinfo: scheme://user:secret@host -> scheme://user:***@host
  static const std::regex userinfo("(://[^/@:?]*):[^@/?]*@");
  // libpq keywords: password=secret or password='se cret'
  static const std::regex keyword("(password\\s*=\\s*)('([^'\\\\]|\\\\.)*'|[^\\s&]*)",
                                  std::regex::icase);
  std::string out = std::regex_replace(text, userinfo, "$1:***@");
  return std::regex_replace(out, keyword, "$1***");
}

}  // namespace tvac

namespace tvac {

std::string serverAddressProblem(const std::string& text,
                                 std::initializer_list<const char*> schemes) {
  const auto url = parseUrl(text);
  bool known = false;
  std::string list;
  for (const char* sc : schemes) {
    known = known || (url && url->scheme == sc);
    list += std::string(list.empty() ? "" : " or ") + sc + "://";
  }
  if (!known)
    return "'" + redactedUrl(text) + "' is not a server address: use " + list + "host[:port]";
  const char* kWhy =
      "; give it in the environment or the secrets file (docs/lab.md): a campaign file is "
      "recorded with every run, a command line shows in process lists";
  if (url->has_password) return "'" + redactedUrl(text) + "' carries a password" + kWhy;
  // A secret in the query (?password=, ?sslpassword=, a token): refused, never echoed.
  std::string q = url->query;
  while (!q.empty()) {
    const auto amp = q.find('&');
    std::string key = q.substr(0, std::min(q.find('='), amp));
    q = amp == std::string::npos ? "" : q.substr(amp + 1);
    for (auto& ch : key) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    for (const char* secret : {"password", "passwd", "secret", "token"}) {
      if (key.find(secret) == std::string::npos) continue;
      const auto at = text.find('?');
      return "'" + text.substr(0, at) + "?...' carries a secret in its query ('" + key + "')" +
             kWhy;
    }
  }
  return "";
}

}  // namespace tvac
