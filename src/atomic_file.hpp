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

/// The whole file at `path`; throws FileError naming it when it cannot be read.
std::string read_file(const std::string& path);
/// The same into `out`; false (and `out` unspecified) when it cannot be read.
bool try_read_file(const std::string& path, std::string& out);

}  // namespace ftstune
