#pragma once
// The files one command writes, declared before the work and checked then (exit 2 when a
// path cannot be written, before anything is computed), and written all-or-nothing:
//   - single files (--out FILE, --json FILE) are staged as temporaries beside their target
//     and renamed into place together by commit();
//   - an output directory (--out DIR) loses its old MANIFEST.json when declared; its files
//     are written as the command goes, and MANIFEST.json (the files, the command, the
//     versions) is written last by commit(), so a directory without a manifest is partial.
// Temporaries not committed are removed when the Outputs object goes away.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "src/atomic_file.hpp"

namespace ftstune {

class Outputs {
 public:
  explicit Outputs(std::string command) : command_(std::move(command)) {}
  ~Outputs();
  Outputs(const Outputs&) = delete;
  Outputs& operator=(const Outputs&) = delete;

  /// A file the command will write (empty path: none). Throws UsageError when its folder
  /// cannot be created or written, when it exists and is not a regular file (a device, FIFO,
  /// symbolic link or folder is never replaced), or when another output of the command has
  /// the same path or is a folder holding it. Nothing is created yet. Declare outputs after the
  /// problem is loaded (bad input writes nothing) and before the work.
  void file(const std::string& path);
  /// An output directory: checked writable and not holding (or the same as) another output
  /// (nothing created yet); its old MANIFEST.json is removed, so until commit() it reads as
  /// partial.
  void directory(const std::string& path);

  /// Stages the text of a declared file.
  void stage(const std::string& path, const std::string& text);
  /// Records a file written inside a declared directory (for its manifest).
  void wrote(const std::string& path);
  /// Writes a file inside a declared directory (atomically) and records it.
  void put(const std::string& path, const std::string& text);

  /// Renames the staged files into place and writes each directory's manifest; `note` goes
  /// into the manifests (e.g. the run's status).
  void commit(const std::string& note = "complete");


 private:
  void plan(const std::string& path, bool is_dir);  // the output plan: no two outputs overlap
  std::string command_;
  std::vector<std::pair<std::string, bool>> planned_;  // (path, is a directory)
  bool durable_ = false;  // fsync the files and their folders (off: the commands' outputs are not a store)
  std::vector<std::string> declared_files_, directories_;
  std::vector<AtomicFile> staged_;
  std::vector<std::string> written_;
};

/// Throws UsageError unless `path` is a directory that exists and can be written, or can be
/// created (its nearest existing folder is writable); creates nothing. For output
/// directories with their own manifest (a campaign's).
void check_output_directory(const std::string& path);

/// "a FIFO", "a character device", ...: what a path that is not a regular file is, for errors.
std::string kind_of(const std::filesystem::file_status& st);

/// The command line as one string, for manifests (set by main).
std::string& command_line();

/// Every output declared by this process and every one committed (for the line main prints
/// when a command is interrupted).
struct OutputLedger {
  std::vector<std::string> declared, committed;
  /// "complete: a, b; not written or partial (no MANIFEST.json): c" or "nothing was written".
  std::string describe() const;
};
OutputLedger& output_ledger();

}  // namespace ftstune
