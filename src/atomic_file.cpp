// The atomic file writer (src/atomic_file.hpp), on POSIX so that fsync is available.

#include "src/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "src/errors.hpp"

namespace ftstune {
namespace fs = std::filesystem;

namespace {
std::string reason() { return std::strerror(errno); }

void fsync_dir(const std::string& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) throw FileError("cannot open the folder " + dir + " to fsync it: " + reason());
  const int rc = ::fsync(fd);
  const std::string why = rc == 0 ? std::string() : reason();
  ::close(fd);
  if (rc != 0) throw FileError("cannot fsync the folder " + dir + ": " + why);
}
}  // namespace

AtomicFile::AtomicFile(std::string path, bool durable)
    : path_(std::move(path)), tmp_(path_ + ".tmp-" + std::to_string(::getpid())), durable_(durable) {
  struct stat st;
  if (::lstat(path_.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
    throw FileError(path_ + ": exists and is not a regular file (a folder, device, FIFO or symbolic link): not replaced");
  fp_ = std::fopen(tmp_.c_str(), "wb");
  if (!fp_) throw FileError(path_ + ": cannot write (could not create " + tmp_ + ": " + reason() + ")");
  std::setvbuf(fp_, nullptr, _IOFBF, 1 << 20);
}

AtomicFile::AtomicFile(AtomicFile&& o) noexcept
    : path_(std::move(o.path_)), tmp_(std::move(o.tmp_)), durable_(o.durable_), fp_(o.fp_), closed_(o.closed_),
      published_(o.published_) {
  o.fp_ = nullptr;
  o.published_ = true;  // the moved-from object removes nothing
}

AtomicFile::~AtomicFile() {
  if (fp_) std::fclose(fp_);
  if (!published_) std::remove(tmp_.c_str());
}

void AtomicFile::fail(const std::string& what) {
  const std::string why = reason();
  if (fp_) std::fclose(fp_);
  fp_ = nullptr;
  std::remove(tmp_.c_str());
  published_ = true;  // nothing left to remove
  throw FileError(path_ + ": " + what + ": " + why);
}

void AtomicFile::write(const char* data, std::size_t n) {
  if (!fp_ || closed_) throw std::logic_error("AtomicFile::write after close: " + path_);
  if (n && std::fwrite(data, 1, n, fp_) != n) fail("cannot write " + tmp_);
}

void AtomicFile::close() {
  if (closed_) return;
  if (!fp_) throw std::logic_error("AtomicFile::close of a failed file: " + path_);
  if (std::fflush(fp_) != 0) fail("cannot write " + tmp_);
  if (durable_ && ::fsync(::fileno(fp_)) != 0) fail("cannot fsync " + tmp_);
  const int rc = std::fclose(fp_);
  fp_ = nullptr;
  if (rc != 0) fail("cannot close " + tmp_);
  closed_ = true;
}

void AtomicFile::publish() {
  if (!closed_ || published_) throw std::logic_error("AtomicFile::publish before close or twice: " + path_);
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) fail("cannot rename " + tmp_ + " into place");
  published_ = true;
  if (durable_) fsync_dir(fs::path(path_).parent_path().string());
}

void write_file_atomic(const std::string& path, const std::string& bytes, bool durable) {
  AtomicFile f(path, durable);
  f.write(bytes);
  f.commit();
}

std::string read_file_reason(const std::string& path, std::string& out, std::size_t max_bytes) {
  if (path.empty()) return "an empty path";
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return reason();
  struct stat st;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    const std::string why = S_ISDIR(st.st_mode)   ? "a folder, not a file"
                            : S_ISFIFO(st.st_mode) ? "a FIFO, not a regular file"
                                                   : "not a regular file (a device or socket?)";
    ::close(fd);
    return why;
  }
  out.clear();
  char buf[1 << 16];
  std::string why;
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      why = reason();  // e.g. EIO: a read error is an error, never an empty file
      break;
    }
    if (n == 0) break;
    if (out.size() + static_cast<std::size_t>(n) > max_bytes) {
      why = "larger than " + std::to_string(max_bytes) + " bytes (the limit for this file)";
      break;
    }
    out.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return why;
}

bool try_read_file(const std::string& path, std::string& out, std::size_t max_bytes) {
  return read_file_reason(path, out, max_bytes).empty();
}

std::string read_file(const std::string& path, std::size_t max_bytes) {
  std::string out;
  const std::string why = read_file_reason(path, out, max_bytes);
  if (!why.empty()) throw FileError(path + ": cannot read (" + why + ")");
  return out;
}

}  // namespace ftstune
