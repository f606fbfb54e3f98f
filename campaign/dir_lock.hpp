#pragma once
// An exclusive flock(2) on DIR/.lock for the lifetime of the object: two processes never
// write one campaign directory at once (e.g. a resume started while the rank 0 of a killed
// mpirun is still saving its manifest). The kernel drops the lock when the process dies.

#include <string>

namespace ftstune::campaign {

inline constexpr const char* kLockName = ".lock";

class DirLock {
 public:
  DirLock() = default;
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;
  ~DirLock();
  /// Creates DIR if needed and takes the lock, waiting up to wait_s: throws InputError when
  /// another process keeps it past wait_s, FileError when DIR or its lock cannot be made.
  void acquire(const std::string& dir, double wait_s);

 private:
  int fd_ = -1;
};

/// DIR does not exist, or holds nothing but its lock file.
bool dir_is_empty_or_absent(const std::string& dir);

}  // namespace ftstune::campaign
