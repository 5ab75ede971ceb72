#include "common/text_file.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "common/input_error.h"

namespace tvac {

void checkInputFile(const std::string& path, std::uintmax_t max_bytes) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int e = errno;
    throw InputError(path, 0, "",
                     std::string("cannot open the file: ") + std::strerror(e) +
                         (e == ENOENT ? " (check the path; relative paths in a campaign are "
                                        "taken from the campaign's folder)"
                                      : ""));
  }
  if (S_ISDIR(st.st_mode)) throw InputError(path, 0, "", "is a folder, not a file");
  if (!S_ISREG(st.st_mode)) {
    const char* what = S_ISFIFO(st.st_mode)   ? "a FIFO"
                       : S_ISCHR(st.st_mode)  ? "a character device"
                       : S_ISBLK(st.st_mode)  ? "a block device"
                       : S_ISSOCK(st.st_mode) ? "a socket"
                                              : "not a regular file";
    throw InputError(path, 0, "",
                     std::string("is ") + what + ", not a regular file: give the path of a file");
  }
  if (static_cast<std::uintmax_t>(st.st_size) > max_bytes) {
    throw InputError(path, 0, "",
                     "is " + std::to_string(static_cast<std::uintmax_t>(st.st_size)) +
                         " bytes; a file of this kind is at most " + std::to_string(max_bytes) +
                         " bytes (is it the right file?)");
  }
}

std::string readTextFile(const std::string& path, std::uintmax_t max_bytes) {
  checkInputFile(path, max_bytes);
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path, 0, "", "cannot open the file (does it exist and is it readable?)");
  // Read at most the cap even if the file grew since it was checked.
  std::string text;
  char chunk[65536];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes) {
      throw InputError(path, 0, "",
                       "grew past " + std::to_string(max_bytes) + " bytes while it was read");
    }
  }
  return text;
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
