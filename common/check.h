#pragma once
/// Invariant checks, kept apart from input errors (STYLE.md, after Drake's DEMAND): a broken
/// internal assumption is a bug of ours, not something a user can fix, so it is not an
/// InputError. TVAC_CHECK(condition, message) throws InvariantError naming the file and line of
/// the check; it stays on in release builds (each check is cheap and guards what would otherwise
/// be undefined behaviour). Input a user gave is checked with the readers' own errors.

#include <stdexcept>
#include <string>

namespace tvac {

class InvariantError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

[[noreturn]] inline void invariantFailed(const char* condition, const std::string& message,
                                         const char* file, int line) {
  throw InvariantError(std::string("internal error (please report): ") + file + ":" +
                       std::to_string(line) + ": " + condition +
                       (message.empty() ? "" : ": " + message));
}

}  // namespace tvac

#define TVAC_CHECK(condition, message)                                                    \
  do {                                                                                    \
    if (!(condition)) ::tvac::invariantFailed(#condition, (message), __FILE__, __LINE__); \
  } while (false)
