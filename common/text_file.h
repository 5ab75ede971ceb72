#pragma once
#include <string>

namespace tvac {

/// The whole content of a file; throws InputError naming the path when it cannot be read.
std::string readTextFile(const std::string& path);

}  // namespace tvac
