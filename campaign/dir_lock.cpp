#include "campaign/dir_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>

#include "src/errors.hpp"

namespace ftstune::campaign {
namespace fs = std::filesystem;

DirLock::~DirLock() {
  if (fd_ >= 0) ::close(fd_);
}

void DirLock::acquire(const std::string& dir, double wait_s) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw FileError("cannot create " + dir + ": " + ec.message());
  const std::string path = (fs::path(dir) / kLockName).string();
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw FileError("cannot open " + path + ": " + std::strerror(errno));
  const auto t0 = std::chrono::steady_clock::now();
  while (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    if (errno != EWOULDBLOCK && errno != EINTR) throw FileError("cannot lock " + path + ": " + std::strerror(errno));
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > wait_s)
      throw InputError(dir + " is being written by another process (" + path + " is locked); wait for it to end");
    ::usleep(50000);
  }
}

bool dir_is_empty_or_absent(const std::string& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return true;
  if (!fs::is_directory(dir, ec)) return false;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename() != kLockName) return false;
  return true;
}

}  // namespace ftstune::campaign
