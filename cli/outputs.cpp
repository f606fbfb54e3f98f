#include "cli/outputs.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli/command.hpp"
#include "cli/output.hpp"
#include "ftstune_version.hpp"
#include "src/atomic_file.hpp"
#include "src/schema.hpp"

namespace ftstune {
namespace fs = std::filesystem;

std::string& command_line() {
  static std::string line;
  return line;
}

OutputLedger& output_ledger() {
  static OutputLedger ledger;
  return ledger;
}

std::string OutputLedger::describe() const {
  std::vector<std::string> pending;
  for (const auto& d : declared) {
    bool done = false;
    for (const auto& c : committed) done = done || c == d;
    if (!done) pending.push_back(d);
  }
  auto list = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + shorten(x);
    return s;
  };
  if (declared.empty()) return "no output was asked for";
  std::string out = committed.empty() ? "nothing is complete" : "complete: " + list(committed);
  if (!pending.empty()) out += "; not written or partial (no MANIFEST.json): " + list(pending);
  return out;
}

namespace {

/// Proves that `dir` can be created and written without creating it: the nearest folder
/// that exists must be a writable directory (a probe file is created there and removed).
void check_writable_dir(const fs::path& dir_in, const std::string& what) {
  fs::path dir = dir_in.empty() ? fs::path(".") : dir_in;
  std::error_code ec;
  fs::path existing = dir;
  while (!existing.empty() && !fs::exists(existing, ec)) existing = existing.parent_path();
  if (existing.empty()) existing = ".";
  if (!fs::is_directory(existing, ec))
    throw UsageError(shorten(what) + ": cannot create the folder " + shorten(dir.string()) + " (" +
                     shorten(existing.string()) + " is not a directory)");
  const fs::path probe = existing / (".ftstune-write-test-" + std::to_string(getpid()));
  {
    std::ofstream f(probe);
    if (!f) throw UsageError(shorten(what) + ": cannot write in " + shorten(existing.string()));
  }
  fs::remove(probe, ec);
}

}  // namespace

std::string kind_of(const fs::file_status& st) {
  switch (st.type()) {
    case fs::file_type::symlink: return "a symbolic link";
    case fs::file_type::character: return "a character device";
    case fs::file_type::block: return "a block device";
    case fs::file_type::fifo: return "a FIFO";
    case fs::file_type::socket: return "a socket";
    case fs::file_type::directory: return "a folder";
    case fs::file_type::regular: return "a regular file";
    default: return "not a regular file";
  }
}

void check_output_directory(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);  // a symbolic link to a folder is that folder
  if (fs::is_symlink(fs::symlink_status(path, ec)) && !fs::exists(st))
    throw UsageError(shorten(path) + ": a symbolic link to nothing: refused (name a folder, or a path that does not exist)");
  if (fs::exists(st) && !fs::is_directory(st))
    throw UsageError(shorten(path) + ": exists and is not a directory (" + kind_of(st) + "): refused, not replaced");
  check_writable_dir(fs::path(path), path);
}

Outputs::~Outputs() = default;  // staged files not committed: their temporaries go with them

namespace {
/// The path as one spelling for comparisons: absolute, its existing part with symbolic
/// links resolved, `.` and `..` removed.
fs::path spelling(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
  return ec ? fs::absolute(path).lexically_normal() : p.lexically_normal();
}
/// Whether `inner` is `outer` or lies under it.
bool within(const fs::path& inner, const fs::path& outer) {
  const fs::path rel = inner.lexically_relative(outer);
  return !rel.empty() && *rel.begin() != "..";
}
}  // namespace

void Outputs::plan(const std::string& path, bool is_dir) {
  const fs::path me = spelling(path);
  for (const auto& [other, other_dir] : planned_) {
    const fs::path them = spelling(other);
    if (me == them)
      throw UsageError(shorten(path) + ": named twice as an output (" + shorten(other) + "): each output needs its own path");
    // an output inside a declared folder, or a path through a declared file (--json od/x.json
    // with --out od, a file): either would replace the other's
    const bool me_inside = within(me, them) && me != them, them_inside = within(them, me) && me != them;
    if ((me_inside && !other_dir) || (them_inside && !is_dir))
      throw UsageError(shorten(me_inside ? path : other) + ": its folder " + shorten(me_inside ? other : path) +
                       " is another output file of the command: choose paths that do not overlap");
    if (me_inside || them_inside)
      throw UsageError(shorten(me_inside ? path : other) + ": inside the output folder " +
                       shorten(me_inside ? other : path) + ", which the command writes itself: choose a path outside it");
  }
  planned_.emplace_back(path, is_dir);
}

void Outputs::file(const std::string& path) {
  if (path.empty()) return;
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(path, ec);
  if (fs::is_directory(st)) throw UsageError(shorten(path) + ": is a directory (expected a file name)");
  if (fs::exists(st) && !fs::is_regular_file(st))
    throw UsageError(shorten(path) + ": exists and is not a regular file (" + kind_of(st) + "): refused, not replaced");
  check_writable_dir(fs::path(path).parent_path(), path);
  plan(path, false);
  declared_files_.push_back(path);
  output_ledger().declared.push_back(path);
}

void Outputs::directory(const std::string& path) {
  if (path.empty()) return;
  check_output_directory(path);
  plan(path, true);
  std::error_code ec;
  fs::remove(fs::path(path) / "MANIFEST.json", ec);
  directories_.push_back(path);
  output_ledger().declared.push_back(path);
}

void Outputs::stage(const std::string& path, const std::string& text) {
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty()) fs::create_directories(parent, ec);  // checked creatable by file()
  if (ec) throw FileError(shorten(path) + ": cannot create the folder " + shorten(parent.string()) + ": " + ec.message());
  AtomicFile f(path, durable_);
  f.write(text);
  f.close();  // on disk beside its target; renamed into place by commit()
  staged_.push_back(std::move(f));
}

void Outputs::wrote(const std::string& path) { written_.push_back(path); }

void Outputs::put(const std::string& path, const std::string& text) {
  write_text(path, text);
  wrote(path);
}

void Outputs::commit(const std::string& note) {
  for (AtomicFile& f : staged_) {
    f.publish();
    output_ledger().committed.push_back(f.path());
  }
  staged_.clear();
  for (const std::string& dir : directories_) {
    nlohmann::json files = nlohmann::json::array();
    for (const std::string& w : written_) {
      const fs::path rel = fs::path(w).lexically_relative(dir);
      if (!rel.empty() && *rel.begin() != "..") files.push_back(rel.generic_string());
    }
    const nlohmann::json manifest = {{"complete", true},  {"status", note},
                                     {"command", command_},  {"command_line", command_line()},
                                     {"files", files},       {"versions", versions_json()}};
    write_text((fs::path(dir) / "MANIFEST.json").string(), manifest.dump(2) + "\n");
    output_ledger().committed.push_back(dir);
  }
}

}  // namespace ftstune
