#pragma once
// The one way ftstune writes a file: all or nothing. The bytes go to a temporary beside the
// target (its name + ".tmp-" + the process id), are flushed (and fsynced, with the folder
// after the rename, when `durable`), then renamed into place; on any failure the temporary is
// removed and the target is untouched. Failures throw FileError naming the path and the
// system's reason (a full disk on write, fsync or rename included); a target that exists and
// is not a regular file (a folder, device, FIFO or symbolic link) is refused, not replaced.

#include <cstddef>
#include <cstdio>
#include <string>

namespace ftstune {

/// The largest file ftstune reads by default (a campaign block, a manifest, a certificate):
/// 1 GiB. Problem files have their own, smaller limit (kMaxProblemFileBytes).
inline constexpr std::size_t kMaxInputFileBytes = std::size_t(1) << 30;

/// A file written piece by piece, published by commit() (or staged by close(), published
/// later by publish(): several files renamed into place together). Not committed: removed.
class AtomicFile {
 public:
  AtomicFile(std::string path, bool durable);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  AtomicFile(AtomicFile&& o) noexcept;
  AtomicFile& operator=(AtomicFile&&) = delete;

  void write(const char* data, std::size_t n);
  void write(const std::string& s) { write(s.data(), s.size()); }
  /// Flushes, fsyncs (durable) and closes the temporary: every byte is on disk but not yet
  /// in place.
  void close();
  /// Renames the closed temporary into place (and fsyncs the folder when durable).
  void publish();
  /// close() then publish().
  void commit() {
    close();
    publish();
  }
  const std::string& path() const { return path_; }

 private:
  [[noreturn]] void fail(const std::string& what);
  std::string path_, tmp_;
  bool durable_;
  std::FILE* fp_ = nullptr;
  bool closed_ = false, published_ = false;
};

/// Writes `bytes` to `path` atomically (AtomicFile); throws FileError.
void write_file_atomic(const std::string& path, const std::string& bytes, bool durable = false);

/// The whole regular file at `path` (at most max_bytes); throws FileError naming it and the
/// reason when it cannot be read: missing, a folder, a FIFO or device (opened without
/// blocking, so a FIFO never hangs the reader), a read error, or over the limit.
std::string read_file(const std::string& path, std::size_t max_bytes = kMaxInputFileBytes);
/// Reads the regular file at `path` into `out` (at most max_bytes); "" or the reason it
/// cannot ("a FIFO, not a regular file", "larger than ... bytes", the system's reason).
std::string read_file_reason(const std::string& path, std::string& out, std::size_t max_bytes);
/// The same into `out`; false (and `out` unspecified) when it cannot be read.
bool try_read_file(const std::string& path, std::string& out, std::size_t max_bytes = kMaxInputFileBytes);

}  // namespace ftstune
