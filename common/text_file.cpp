#include "common/text_file.h"

#include <fstream>
#include <sstream>

#include "common/input_error.h"

namespace tvac {

std::string readTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path, 0, "", "cannot open the file (does it exist and is it readable?)");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string readSpec(const std::string& spec, const EmbeddedFiles& builtins) {
  constexpr std::string_view kPrefix = "builtin:";
  if (!spec.starts_with(kPrefix)) return readTextFile(spec);
  if (auto text = builtins.find(std::string_view(spec).substr(kPrefix.size()))) {
    return std::string(*text);
  }
  std::string known;
  for (auto k : builtins.names()) known += " builtin:" + std::string(k);
  throw InputError(spec, 0, "",
                   std::string("no such built-in ") + builtins.what + "; built-in:" + known);
}

}  // namespace tvac
