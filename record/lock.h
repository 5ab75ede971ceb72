#pragma once
/// Who writes a campaign record: the writer holds an exclusive lock on <record>.lock (flock) for
/// as long as it has the record open. The kernel drops the lock when the process dies, however it
/// dies, so a reader can tell a run that is still being recorded from one whose bench was killed.

#include <string>

namespace tvac::record {

class RecordLock {
 public:
  /// Tries to take the lock of `record` (never waits).
  explicit RecordLock(const std::string& record);
  ~RecordLock();
  RecordLock(const RecordLock&) = delete;
  RecordLock& operator=(const RecordLock&) = delete;

  bool held() const { return fd_ >= 0; }
  static std::string pathFor(const std::string& record) { return record + ".lock"; }
  /// True while some process holds the lock: a bench is recording to `record` right now.
  static bool writerAlive(const std::string& record);

 private:
  int fd_ = -1;
};

}  // namespace tvac::record
