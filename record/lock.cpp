#include "record/lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace tvac::record {

RecordLock::RecordLock(const std::string& record) {
  const int fd = ::open(pathFor(record).c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return;
  }
  fd_ = fd;
}

RecordLock::~RecordLock() {
  if (fd_ < 0) return;
  ::flock(fd_, LOCK_UN);
  ::close(fd_);
}

bool RecordLock::writerAlive(const std::string& record) {
  const int fd = ::open(pathFor(record).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;  // never written by a bench that locks: nobody is writing now
  const bool taken = ::flock(fd, LOCK_SH | LOCK_NB) != 0;
  if (!taken) ::flock(fd, LOCK_UN);
  ::close(fd);
  return taken;
}

}  // namespace tvac::record
