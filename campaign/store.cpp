#include "campaign/store.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "campaign/stats.hpp"

namespace ftstune::campaign {

namespace fs = std::filesystem;

namespace {

constexpr char kBlockMagic[9] = "FTSBLK01";
constexpr const char* kManifestName = "manifest.txt";

// ---------- small file helpers (POSIX, so that fsync is available) ----------

std::string errno_text() { return std::strerror(errno); }

bool read_file(const std::string& path, std::string& out) {
  std::FILE* fp = std::fopen(path.c_str(), "rb");
  if (!fp) return false;
  out.clear();
  char buf[1 << 16];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, fp)) > 0) out.append(buf, n);
  const bool ok = !std::ferror(fp);
  std::fclose(fp);
  return ok;
}

std::string fsync_dir(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return "cannot open directory " + dir + ": " + errno_text();
  const int rc = ::fsync(fd);
  ::close(fd);
  return rc == 0 ? std::string() : "cannot fsync directory " + dir + ": " + errno_text();
}

/// Streams a file to `path` through `path.tmp`: written, fsynced (if durable), renamed.
class AtomicFile {
 public:
  AtomicFile(std::string path, bool durable) : path_(std::move(path)), tmp_(path_ + ".tmp"), durable_(durable) {
    fp_ = std::fopen(tmp_.c_str(), "wb");
    if (!fp_) error_ = "cannot create " + tmp_ + ": " + errno_text();
    else std::setvbuf(fp_, nullptr, _IOFBF, 1 << 20);
  }
  ~AtomicFile() {
    if (fp_) {
      std::fclose(fp_);
      std::remove(tmp_.c_str());
    }
  }
  void write(const char* data, std::size_t n) {
    if (fp_ && error_.empty() && std::fwrite(data, 1, n, fp_) != n) error_ = "cannot write " + tmp_ + ": " + errno_text();
  }
  void write(const std::string& s) { write(s.data(), s.size()); }
  /// Returns an empty string or the error.
  std::string commit() {
    if (!error_.empty()) return error_;
    if (std::fflush(fp_) != 0) return "cannot write " + tmp_ + ": " + errno_text();
    if (durable_ && ::fsync(::fileno(fp_)) != 0) return "cannot fsync " + tmp_ + ": " + errno_text();
    const int rc = std::fclose(fp_);
    fp_ = nullptr;
    if (rc != 0) return "cannot close " + tmp_ + ": " + errno_text();
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0) return "cannot rename " + tmp_ + " to " + path_ + ": " + errno_text();
    if (durable_) return fsync_dir(fs::path(path_).parent_path().string());
    return {};
  }

 private:
  std::string path_, tmp_, error_;
  bool durable_;
  std::FILE* fp_ = nullptr;
};

std::string write_file_atomic(const std::string& path, const std::string& bytes, bool durable) {
  AtomicFile f(path, durable);
  f.write(bytes);
  return f.commit();
}

std::string block_path(const std::string& dir, std::uint64_t id) {
  char name[64];
  std::snprintf(name, sizeof name, "block-%08" PRIu64 ".bin", id);
  return (fs::path(dir) / "blocks" / name).string();
}

std::string manifest_path(const std::string& dir) { return (fs::path(dir) / kManifestName).string(); }

std::uint64_t block_count(const CampaignSpec& s) { return (s.samples + s.block_size - 1) / s.block_size; }
std::uint64_t block_first(const CampaignSpec& s, std::uint64_t b) { return b * s.block_size; }
std::uint64_t block_samples(const CampaignSpec& s, std::uint64_t b) {
  return std::min(s.block_size, s.samples - block_first(s, b));
}

// ---------- text escapes ----------

std::string escape(const std::string& s) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : s) {
    if (c <= 0x20 || c >= 0x7f || c == '%') {
      out += '%';
      out += hex[c >> 4];
      out += hex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

bool unescape(const std::string& s, std::string& out) {
  out.clear();
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '%') {
      out += s[i];
      continue;
    }
    if (i + 2 >= s.size()) return false;
    const auto hexval = [](char c) -> int {
      if (c >= '0' && c <= '9') return c - '0';
      if (c >= 'A' && c <= 'F') return c - 'A' + 10;
      return -1;
    };
    const int hi = hexval(s[i + 1]), lo = hexval(s[i + 2]);
    if (hi < 0 || lo < 0) return false;
    out += static_cast<char>(hi * 16 + lo);
    i += 2;
  }
  return true;
}

bool parse_u64(const std::string& s, std::uint64_t& v) {
  if (s.empty() || s.size() > 20) return false;
  v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    const std::uint64_t d = static_cast<std::uint64_t>(c - '0');
    if (v > (UINT64_MAX - d) / 10) return false;
    v = v * 10 + d;
  }
  return true;
}

bool parse_double(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

// ---------- blocks ----------

std::string block_header(std::uint64_t id, std::uint64_t first, std::uint64_t count) {
  std::string h(kBlockMagic, 8);
  exec::put_u64(h, id);
  exec::put_u64(h, first);
  exec::put_u64(h, count);
  return h;
}

/// Checks a block file's bytes against the manifest entry and the spec; empty or the reason.
std::string check_block(const CampaignSpec& spec, const Manifest::Block& b, const std::string& bytes) {
  if (bytes.size() != b.bytes) return "size " + std::to_string(bytes.size()) + " != " + std::to_string(b.bytes);
  if (exec::fnv1a64(bytes) != b.hash) return "checksum mismatch";
  if (bytes.compare(0, 8, kBlockMagic) != 0) return "bad magic";
  std::size_t pos = 8;
  std::uint64_t id, first, count;
  exec::get_u64(bytes, pos, id);
  exec::get_u64(bytes, pos, first);
  exec::get_u64(bytes, pos, count);
  if (id != b.id || first != block_first(spec, b.id) || count != block_samples(spec, b.id) || count != b.samples)
    return "header does not match block " + std::to_string(b.id);
  return {};
}

/// Cheap structural validation of a sample function's record (on the compute thread).
std::string check_record(const CampaignSpec& spec, const exec::Record& r) {
  if (r.row.find_first_of("\r\n") != std::string::npos) return "its CSV row contains a line break";
  if (r.figures.size() != spec.summary.figures.size())
    return "it has " + std::to_string(r.figures.size()) + " figures, the summary spec names " +
           std::to_string(spec.summary.figures.size());
  const std::size_t nc = spec.summary.criteria.size();
  if (nc < 64 && (r.fail_bits >> nc) != 0)
    return "fail_bits sets a bit at or above the " + std::to_string(nc) + " criteria";
  return {};
}

/// Writes samples.csv and summary.json from the blocks (verified again), then what the
/// finisher writes; "" or the error.
std::string finalize(const std::string& dir, const Manifest& m, bool durable, const Finisher& finisher,
                     CampaignSummary& summary) {
  const CampaignSpec& spec = m.spec;
  const std::size_t nc = spec.summary.criteria.size(), nf = spec.summary.figures.size();
  std::vector<std::uint64_t> fail_counts(nc, 0);
  std::uint64_t failed = 0;
  std::vector<std::vector<double>> figures(nf);
  for (auto& v : figures) v.reserve(static_cast<std::size_t>(spec.samples));
  AtomicFile csv((fs::path(dir) / "samples.csv").string(), durable);
  csv.write(spec.csv_header);
  csv.write("\n", 1);
  std::string bytes;
  exec::Record rec;
  std::uint64_t expect = 0;
  for (const Manifest::Block& b : m.blocks) {
    if (!read_file(block_path(dir, b.id), bytes)) return "cannot read " + block_path(dir, b.id);
    if (std::string why = check_block(spec, b, bytes); !why.empty()) return block_path(dir, b.id) + ": " + why;
    std::size_t pos = 8 + 24;
    for (std::uint64_t j = 0; j < b.samples; ++j) {
      std::uint64_t index = 0;
      if (!exec::parse_record(bytes, pos, index, rec) || index != expect)
        return block_path(dir, b.id) + ": record " + std::to_string(j) + " is malformed";
      csv.write(rec.row);
      csv.write("\n", 1);
      if (rec.fail_bits) ++failed;
      for (std::size_t c = 0; c < nc; ++c) fail_counts[c] += (rec.fail_bits >> c) & 1u;
      for (std::size_t k = 0; k < nf; ++k) figures[k].push_back(rec.figures[k]);
      if (finisher.record) finisher.record(index, rec);
      ++expect;
    }
    if (pos != bytes.size()) return block_path(dir, b.id) + ": trailing bytes";
  }
  if (expect != spec.samples) return "blocks hold " + std::to_string(expect) + " samples, not " + std::to_string(spec.samples);
  if (std::string e = csv.commit(); !e.empty()) return e;
  summary = summarize_records(spec.summary, spec.samples, fail_counts, failed, figures);
  if (std::string e = write_file_atomic((fs::path(dir) / "summary.json").string(), summary_json(spec, summary), durable);
      !e.empty())
    return e;
  return finisher.write ? finisher.write(dir, summary) : std::string();
}

/// Writes the spec's attachments into DIR; "" or the error.
std::string write_attachments(const std::string& dir, const CampaignSpec& spec, bool durable) {
  for (const Attachment& a : spec.attachments)
    if (std::string e = write_file_atomic((fs::path(dir) / a.name).string(), a.text, durable); !e.empty()) return e;
  return {};
}

constexpr const char* kLockName = ".lock";

bool dir_is_empty_or_absent(const std::string& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return true;
  if (!fs::is_directory(dir, ec)) return false;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename() != kLockName) return false;
  return true;
}

/// An exclusive flock(2) on DIR/.lock for the lifetime of the object: two processes never
/// write one campaign directory at once (e.g. a resume started while the rank 0 of a killed
/// mpirun is still saving its manifest). The kernel drops the lock when the process dies.
class DirLock {
 public:
  DirLock() = default;
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;
  ~DirLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  /// Creates DIR if needed and takes the lock, waiting up to wait_s; empty or the error.
  std::string acquire(const std::string& dir, double wait_s) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return "cannot create " + dir + ": " + ec.message();
    const std::string path = (fs::path(dir) / kLockName).string();
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) return "cannot open " + path + ": " + errno_text();
    const auto t0 = std::chrono::steady_clock::now();
    while (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      if (errno != EWOULDBLOCK && errno != EINTR) return "cannot lock " + path + ": " + errno_text();
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > wait_s)
        return dir + " is being written by another process (" + path + " is locked); wait for it to end";
      ::usleep(50000);
    }
    return {};
  }

 private:
  int fd_ = -1;
};

}  // namespace

// ---------- public helpers ----------

const char* to_string(CampaignStatus s) {
  switch (s) {
    case CampaignStatus::kComplete: return "complete";
    case CampaignStatus::kShardComplete: return "shard complete";
    case CampaignStatus::kInterrupted: return "interrupted";
    case CampaignStatus::kSampleFailed: return "sample failed";
    case CampaignStatus::kRankLost: return "rank lost";
    case CampaignStatus::kBadInput: return "bad input";
    case CampaignStatus::kIoError: return "I/O error";
  }
  return "?";
}

Shard Shard::parse(const std::string& text) {
  const auto slash = text.find('/');
  Shard s;
  if (slash == std::string::npos || !parse_u64(text.substr(0, slash), s.index) ||
      !parse_u64(text.substr(slash + 1), s.count) || s.count == 0 || s.index >= s.count)
    throw std::invalid_argument("--shard must be I/N with integers 0 <= I < N, got '" + text + "'");
  return s;
}

std::string Shard::str() const { return std::to_string(index) + "/" + std::to_string(count); }

std::vector<std::uint64_t> shard_blocks(std::uint64_t blocks, const Shard& shard) {
  std::vector<std::uint64_t> out;
  for (std::uint64_t b = shard.index; b < blocks; b += shard.count) out.push_back(b);
  return out;
}

Attachment attachment(const std::string& name, const std::string& text) { return {name, text, exec::fnv1a64(text)}; }

std::string check_spec(const CampaignSpec& s) {
  if (s.samples == 0) return "samples must be > 0";
  for (const Attachment& a : s.attachments)
    if (a.name.empty() || a.name.find_first_of("/\\") != std::string::npos || a.name[0] == '.' ||
        a.name == kManifestName || a.name == "blocks" || a.name == "samples.csv" || a.name == "summary.json")
      return "attachment name '" + a.name + "' must be a plain file name other than the engine's";
  if (s.block_size == 0) return "block_size must be > 0";
  if (s.csv_header.find_first_of("\r\n") != std::string::npos) return "csv_header must not contain a line break";
  if (s.summary.criteria.size() > 64) return "at most 64 criteria (bits of fail_bits)";
  for (double q : s.summary.quantile_levels)
    if (!(q >= 0.0 && q <= 1.0)) return "quantile levels must be in [0, 1], got " + json_number(q);
  if (!(s.summary.confidence > 0.0 && s.summary.confidence < 1.0)) return "confidence must be in (0, 1)";
  return {};
}

std::string spec_mismatch(const CampaignSpec& a, const CampaignSpec& b) {
  if (a.samples != b.samples) return "samples (" + std::to_string(a.samples) + " vs " + std::to_string(b.samples) + ")";
  if (a.seed != b.seed) return "seed (" + std::to_string(a.seed) + " vs " + std::to_string(b.seed) + ")";
  if (a.block_size != b.block_size)
    return "block_size (" + std::to_string(a.block_size) + " vs " + std::to_string(b.block_size) + ")";
  if (a.fingerprint != b.fingerprint) return "fingerprint (the sample function's configuration differs)";
  if (a.csv_header != b.csv_header) return "csv_header";
  if (a.summary.criteria != b.summary.criteria) return "summary criteria";
  if (a.summary.figures != b.summary.figures) return "summary figures";
  if (a.summary.quantile_levels != b.summary.quantile_levels) return "summary quantile levels";
  if (a.summary.confidence != b.summary.confidence) return "summary confidence";
  if (a.attachments.size() != b.attachments.size()) return "attachments";
  for (std::size_t i = 0; i < a.attachments.size(); ++i)
    if (a.attachments[i].name != b.attachments[i].name || a.attachments[i].hash != b.attachments[i].hash)
      return "attachment " + a.attachments[i].name + " (its contents differ)";
  return {};
}

std::string format_manifest(const Manifest& m) {
  std::ostringstream o;
  o << "ftstune-campaign 1\n";
  o << "samples " << m.spec.samples << "\n";
  o << "seed " << m.spec.seed << "\n";
  o << "block_size " << m.spec.block_size << "\n";
  o << "blocks " << block_count(m.spec) << "\n";
  o << "shard " << m.shard.str() << "\n";
  o << "fingerprint " << escape(m.spec.fingerprint) << "\n";
  o << "header " << escape(m.spec.csv_header) << "\n";
  for (const auto& c : m.spec.summary.criteria) o << "criterion " << escape(c) << "\n";
  for (const auto& f : m.spec.summary.figures) o << "figure " << escape(f) << "\n";
  for (double q : m.spec.summary.quantile_levels) o << "quantile " << json_number(q) << "\n";
  o << "confidence " << json_number(m.spec.summary.confidence) << "\n";
  char hash[17];
  for (const auto& a : m.spec.attachments) {
    std::snprintf(hash, sizeof hash, "%016" PRIx64, a.hash);
    o << "attachment " << escape(a.name) << " " << hash << "\n";
  }
  for (const auto& b : m.blocks) {
    std::snprintf(hash, sizeof hash, "%016" PRIx64, b.hash);
    o << "block " << b.id << " " << b.samples << " " << b.bytes << " " << hash << "\n";
  }
  o << "state " << (m.complete ? "complete" : "partial") << "\n";
  o << "end\n";
  return o.str();
}

bool parse_manifest(const std::string& text, Manifest& m, std::string& error) {
  m = Manifest{};
  m.spec.summary.quantile_levels.clear();
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  bool saw_end = false, saw_state = false;
  std::uint64_t blocks_declared = 0;
  auto fail = [&](const std::string& why) {
    error = "manifest line " + std::to_string(lineno) + ": " + why;
    return false;
  };
  while (std::getline(in, line)) {
    ++lineno;
    if (saw_end) return fail("text after 'end'");
    const auto sp = line.find(' ');
    const std::string key = line.substr(0, sp), val = sp == std::string::npos ? "" : line.substr(sp + 1);
    std::string s;
    double d;
    if (lineno == 1) {
      if (line != "ftstune-campaign 1") return fail("not an ftstune campaign manifest (version 1)");
    } else if (key == "samples") {
      if (!parse_u64(val, m.spec.samples)) return fail("bad samples");
    } else if (key == "seed") {
      if (!parse_u64(val, m.spec.seed)) return fail("bad seed");
    } else if (key == "block_size") {
      if (!parse_u64(val, m.spec.block_size) || m.spec.block_size == 0) return fail("bad block_size");
    } else if (key == "blocks") {
      if (!parse_u64(val, blocks_declared)) return fail("bad blocks");
    } else if (key == "shard") {
      try {
        m.shard = Shard::parse(val);
      } catch (const std::exception& e) {
        return fail(e.what());
      }
    } else if (key == "fingerprint") {
      if (!unescape(val, m.spec.fingerprint)) return fail("bad escape");
    } else if (key == "header") {
      if (!unescape(val, m.spec.csv_header)) return fail("bad escape");
    } else if (key == "criterion") {
      if (!unescape(val, s)) return fail("bad escape");
      m.spec.summary.criteria.push_back(s);
    } else if (key == "figure") {
      if (!unescape(val, s)) return fail("bad escape");
      m.spec.summary.figures.push_back(s);
    } else if (key == "quantile") {
      if (!parse_double(val, d)) return fail("bad quantile");
      m.spec.summary.quantile_levels.push_back(d);
    } else if (key == "confidence") {
      if (!parse_double(val, m.spec.summary.confidence)) return fail("bad confidence");
    } else if (key == "attachment") {
      std::istringstream f(val);
      std::string name, h;
      Attachment a;
      if (!(f >> name >> h) || !unescape(name, a.name) || h.size() != 16) return fail("bad attachment entry");
      char* end = nullptr;
      a.hash = std::strtoull(h.c_str(), &end, 16);
      if (end != h.c_str() + 16) return fail("bad attachment hash");
      m.spec.attachments.push_back(a);
    } else if (key == "block") {
      std::istringstream f(val);
      std::string a, b, c, h;
      Manifest::Block blk;
      if (!(f >> a >> b >> c >> h) || !parse_u64(a, blk.id) || !parse_u64(b, blk.samples) || !parse_u64(c, blk.bytes) ||
          h.size() != 16)
        return fail("bad block entry");
      char* end = nullptr;
      blk.hash = std::strtoull(h.c_str(), &end, 16);
      if (end != h.c_str() + 16) return fail("bad block hash");
      if (!m.blocks.empty() && blk.id <= m.blocks.back().id) return fail("blocks out of order");
      m.blocks.push_back(blk);
    } else if (key == "state") {
      if (val != "complete" && val != "partial") return fail("state must be complete or partial");
      m.complete = val == "complete";
      saw_state = true;
    } else if (key == "end") {
      saw_end = true;
    } else {
      return fail("unknown key '" + key + "'");
    }
  }
  if (!saw_end || !saw_state) {
    error = "manifest is truncated (no 'state' or 'end' line)";
    return false;
  }
  if (std::string why = check_spec(m.spec); !why.empty()) {
    error = "manifest: " + why;
    return false;
  }
  if (blocks_declared != block_count(m.spec)) {
    error = "manifest: 'blocks' disagrees with samples and block_size";
    return false;
  }
  for (const auto& b : m.blocks)
    if (b.id >= blocks_declared || b.id % m.shard.count != m.shard.index || b.samples != block_samples(m.spec, b.id)) {
      error = "manifest: block " + std::to_string(b.id) + " does not belong to shard " + m.shard.str() +
              " of this campaign";
      return false;
    }
  return true;
}

CampaignSummary summarize_records(const SummarySpec& ss, std::uint64_t samples,
                                  const std::vector<std::uint64_t>& fail_counts, std::uint64_t failed,
                                  const std::vector<std::vector<double>>& figures) {
  CampaignSummary out;
  out.samples = samples;
  out.failed = failed;
  out.failures = fail_counts;
  out.failure_probability = clopper_pearson(failed, samples, ss.confidence);
  for (std::uint64_t k : fail_counts) out.criteria.push_back(clopper_pearson(k, samples, ss.confidence));
  for (int i = 0; i <= kCdfPoints; ++i) out.cdf_levels.push_back(static_cast<double>(i) / kCdfPoints);
  for (const std::vector<double>& values : figures) {
    std::vector<double> sorted;
    sorted.reserve(values.size());
    for (double x : values)
      if (!std::isnan(x)) sorted.push_back(x);
    std::sort(sorted.begin(), sorted.end());
    out.nan_values.push_back(values.size() - sorted.size());
    std::vector<double> q, cdf;
    for (double p : ss.quantile_levels) q.push_back(sorted.empty() ? NAN : quantile_type7_sorted(sorted, p));
    for (double p : out.cdf_levels) cdf.push_back(sorted.empty() ? NAN : quantile_type7_sorted(sorted, p));
    out.quantiles.push_back(std::move(q));
    out.cdf.push_back(std::move(cdf));
  }
  return out;
}

std::string write_campaign_file(const std::string& path, const std::string& bytes, bool durable) {
  return write_file_atomic(path, bytes, durable);
}

bool read_manifest(const std::string& dir, Manifest& m, std::string& error) {
  std::string text;
  if (!read_file(manifest_path(dir), text)) {
    error = "cannot read " + manifest_path(dir) + " (not a campaign directory?)";
    return false;
  }
  if (!parse_manifest(text, m, error)) {
    error = manifest_path(dir) + ": " + error;
    return false;
  }
  return true;
}

std::string summary_json(const CampaignSpec& spec, const CampaignSummary& sum) {
  using Json = nlohmann::ordered_json;
  const SummarySpec& ss = spec.summary;
  auto interval = [](const ProportionInterval& p) {
    return Json{{"estimate", p.estimate}, {"lower", p.lower}, {"upper", p.upper}, {"confidence", p.confidence}};
  };
  Json j;
  j["samples"] = sum.samples;
  j["seed"] = spec.seed;
  j["passed"] = sum.samples - sum.failed;
  Json failures{{"overall", sum.failed}};
  for (std::size_t c = 0; c < ss.criteria.size(); ++c) failures[ss.criteria[c]] = sum.failures[c];
  j["failures"] = failures;
  j["failure_probability"] = interval(sum.failure_probability);
  Json criteria = Json::object();
  for (std::size_t c = 0; c < ss.criteria.size(); ++c) criteria[ss.criteria[c]] = interval(sum.criteria[c]);
  j["criteria"] = criteria;
  j["quantile_method"] = "type 7 (linear interpolation, h = (n-1)p); NaN values dropped";
  j["quantile_levels"] = ss.quantile_levels;
  Json quantiles = Json::object();
  for (std::size_t k = 0; k < ss.figures.size(); ++k) {
    Json values = Json::array();
    for (double q : sum.quantiles[k]) values.push_back(std::isfinite(q) ? Json(q) : Json(nullptr));
    quantiles[ss.figures[k]] = Json{{"nan", sum.nan_values[k]}, {"values", values}};
  }
  j["quantiles"] = quantiles;
  return j.dump(2) + "\n";
}

// ---------- run ----------

namespace {

CampaignStatus from_exec(exec::ExecStatus s) {
  switch (s) {
    case exec::ExecStatus::kCompleted: return CampaignStatus::kComplete;
    case exec::ExecStatus::kInterrupted: return CampaignStatus::kInterrupted;
    case exec::ExecStatus::kSampleFailed: return CampaignStatus::kSampleFailed;
    case exec::ExecStatus::kRankLost: return CampaignStatus::kRankLost;
    case exec::ExecStatus::kBadInput: return CampaignStatus::kBadInput;
  }
  return CampaignStatus::kBadInput;
}

}  // namespace

CampaignResult run_campaign(const CampaignSpec& spec, const exec::SampleFn& f, const std::string& dir, exec::Executor& executor,
                            const CampaignOptions& options) {
  CampaignResult res;
  const exec::SampleFn checked = [&spec, &f](std::uint64_t i) {
    exec::Record r = f(i);
    if (std::string why = check_record(spec, r); !why.empty())
      throw std::invalid_argument("invalid record for sample " + std::to_string(i) + ": " + why);
    return r;
  };
  const exec::SinkFn no_sink = [](std::uint64_t, exec::Record&&) {};
  exec::ExecOptions eo = options.exec;
  if (eo.group.on())  // the same check on grouped records (a throw: the executor asks `checked`)
    eo.group.run = [&spec, g = eo.group.run](std::uint64_t begin, std::uint64_t n, exec::Record* out) {
      g(begin, n, out);
      for (std::uint64_t j = 0; j < n; ++j)
        if (!check_record(spec, out[j]).empty()) throw std::invalid_argument("invalid record");
    };

  if (!executor.is_writer()) {  // an MPI worker: serve rank 0 until it says the run is over
    res.exec = executor.run({}, checked, no_sink, eo);
    res.status = from_exec(res.exec.status);
    res.message = res.exec.message;
    return res;
  }
  auto refuse = [&](CampaignStatus st, std::string msg) {
    res.exec = executor.run({}, checked, no_sink, eo);  // releases MPI workers
    res.status = st;
    res.message = std::move(msg);
    return res;
  };
  if (std::string why = check_spec(spec); !why.empty()) return refuse(CampaignStatus::kBadInput, "campaign: " + why);
  if (options.shard.count == 0 || options.shard.index >= options.shard.count)
    return refuse(CampaignStatus::kBadInput, "shard must be I/N with 0 <= I < N");

  res.blocks_total = block_count(spec);
  const std::vector<std::uint64_t> owned = shard_blocks(res.blocks_total, options.shard);
  res.blocks_owned = owned.size();
  for (std::uint64_t b : owned) res.samples_owned += block_samples(spec, b);

  // ---- the directory: fresh, or resumed from its manifest ----
  DirLock lock;
  if (std::string e = lock.acquire(dir, options.lock_wait_s); !e.empty())
    return refuse(CampaignStatus::kBadInput, e);
  Manifest man;
  man.spec = spec;
  man.shard = options.shard;
  std::map<std::uint64_t, Manifest::Block> done;
  std::error_code ec;
  const std::string mpath = manifest_path(dir);
  if (fs::exists(mpath, ec)) {
    if (!options.resume)
      return refuse(CampaignStatus::kBadInput, dir + " already holds a campaign (" + kManifestName +
                                                   "); pass --resume to continue it, or choose another output directory");
    std::string text, err;
    Manifest old;
    if (!read_file(mpath, text)) return refuse(CampaignStatus::kIoError, "cannot read " + mpath);
    if (!parse_manifest(text, old, err)) return refuse(CampaignStatus::kBadInput, mpath + ": " + err);
    if (std::string why = spec_mismatch(old.spec, spec); !why.empty())
      return refuse(CampaignStatus::kBadInput, "cannot resume " + dir + ": it is another campaign (differs in " + why + ")");
    if (!(old.shard == options.shard))
      return refuse(CampaignStatus::kBadInput, "cannot resume " + dir + ": it holds shard " + old.shard.str() +
                                                   ", not " + options.shard.str());
    std::string bytes;
    for (const auto& b : old.blocks) {
      if (read_file(block_path(dir, b.id), bytes) && check_block(spec, b, bytes).empty())
        done.emplace(b.id, b);
      else
        ++res.blocks_rejected;
    }
  } else {
    if (!options.resume && !dir_is_empty_or_absent(dir))
      return refuse(CampaignStatus::kBadInput, dir + " exists and is not empty; choose an empty or new output directory");
  }
  fs::create_directories(fs::path(dir) / "blocks", ec);
  if (ec) return refuse(CampaignStatus::kIoError, "cannot create " + dir + "/blocks: " + ec.message());

  auto write_manifest = [&](bool complete) {
    man.blocks.clear();
    for (const auto& [id, b] : done) man.blocks.push_back(b);
    man.complete = complete;
    return write_file_atomic(mpath, format_manifest(man), options.durable);
  };
  if (std::string e = write_manifest(false); !e.empty()) return refuse(CampaignStatus::kIoError, e);
  if (std::string e = write_attachments(dir, spec, options.durable); !e.empty())
    return refuse(CampaignStatus::kIoError, e);

  // ---- the work list: the owned blocks not yet done, as index ranges ----
  std::vector<exec::IndexRange> work;
  std::uint64_t before = 0;
  for (std::uint64_t b : owned) {
    if (done.count(b)) {
      before += block_samples(spec, b);
      continue;
    }
    const exec::IndexRange r{block_first(spec, b), block_first(spec, b) + block_samples(spec, b)};
    if (!work.empty() && work.back().end == r.begin)
      work.back().end = r.end;
    else
      work.push_back(r);
  }

  // ---- the writer: fills one block at a time, commits it, throttles the manifest ----
  std::string io_error;
  std::string buf;
  std::uint64_t cur_block = UINT64_MAX, cur_have = 0, cur_count = 0;
  auto last_manifest = std::chrono::steady_clock::now();
  const exec::SinkFn sink = [&](std::uint64_t index, exec::Record&& rec) {
    if (!io_error.empty()) return;
    const std::uint64_t b = index / spec.block_size;
    if (b != cur_block) {
      cur_block = b;
      cur_have = 0;
      cur_count = block_samples(spec, b);
      buf = block_header(b, block_first(spec, b), cur_count);
    }
    if (index != block_first(spec, b) + cur_have) {
      io_error = "internal error: sample " + std::to_string(index) + " delivered out of order";
      return;
    }
    exec::append_record(buf, index, rec);
    if (++cur_have < cur_count) return;
    if (std::string e = write_file_atomic(block_path(dir, b), buf, options.durable); !e.empty()) {
      io_error = e;
      return;
    }
    done.emplace(b, Manifest::Block{b, cur_count, buf.size(), exec::fnv1a64(buf)});
    res.samples_computed += cur_count;
    cur_block = UINT64_MAX;
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_manifest).count() >= options.manifest_interval_s) {
      last_manifest = now;
      if (std::string e = write_manifest(false); !e.empty()) io_error = e;
    }
  };
  const auto user_should_stop = eo.should_stop;
  eo.should_stop = [&]() { return !io_error.empty() || (user_should_stop && user_should_stop()); };
  eo.on_stop = [&]() {  // save what is complete before waiting for anything
    if (io_error.empty())
      if (std::string e = write_manifest(false); !e.empty()) io_error = e;
  };
  eo.on_progress = [&](std::uint64_t delivered) {
    if (options.on_progress) options.on_progress(delivered, before, res.samples_owned);
  };

  res.exec = executor.run(work, checked, sink, eo);

  const bool all_done = done.size() == owned.size();
  res.blocks_done = done.size();
  res.samples_done = 0;
  for (const auto& [id, b] : done) res.samples_done += b.samples;
  if (std::string e = write_manifest(all_done && options.shard.count > 1); !e.empty() && io_error.empty()) io_error = e;
  const std::string progress = std::to_string(res.blocks_done) + " of " + std::to_string(res.blocks_owned) +
                               " blocks (" + std::to_string(res.samples_done) + " of " +
                               std::to_string(res.samples_owned) + " samples) are complete in " + dir;
  if (!io_error.empty()) {
    res.status = CampaignStatus::kIoError;
    res.message = io_error + "; " + progress;
    return res;
  }
  if (!all_done || !res.exec.ok()) {
    res.status = res.exec.ok() ? CampaignStatus::kInterrupted : from_exec(res.exec.status);
    res.message = res.exec.message + "; " + progress + (res.status == CampaignStatus::kSampleFailed ? "" : "; rerun with --resume to continue");
    return res;
  }
  if (options.shard.count > 1) {
    res.status = CampaignStatus::kShardComplete;
    res.message = "shard " + options.shard.str() + " complete: " + progress + "; merge the shards for the outputs";
    return res;
  }
  if (std::string e = finalize(dir, man, options.durable, options.finisher, res.summary); !e.empty()) {
    res.status = CampaignStatus::kIoError;
    res.message = e;
    return res;
  }
  if (std::string e = write_manifest(true); !e.empty()) {
    res.status = CampaignStatus::kIoError;
    res.message = e;
    return res;
  }
  res.status = CampaignStatus::kComplete;
  res.message = "complete: " + std::to_string(spec.samples) + " samples in " + dir;
  return res;
}

// ---------- merge ----------

CampaignResult merge_campaigns(const std::vector<std::string>& dirs, const std::string& out_dir, bool durable,
                               const Finisher& finisher) {
  CampaignResult res;
  auto bad = [&](std::string msg) {
    res.status = CampaignStatus::kBadInput;
    res.message = "merge: " + std::move(msg);
    return res;
  };
  if (dirs.empty()) return bad("no shard directories given");
  if (!dir_is_empty_or_absent(out_dir)) return bad("output directory " + out_dir + " exists and is not empty");
  std::vector<Manifest> ms(dirs.size());
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    std::string err;
    if (!read_manifest(dirs[i], ms[i], err)) return bad(err);
    if (i > 0)
      if (std::string why = spec_mismatch(ms[0].spec, ms[i].spec); !why.empty())
        return bad(dirs[i] + " is not the same campaign as " + dirs[0] + " (differs in " + why + ")");
  }
  const CampaignSpec& spec = ms[0].spec;
  const std::uint64_t nb = block_count(spec);
  std::vector<int> owner(static_cast<std::size_t>(nb), -1);
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    if (!ms[i].complete)
      return bad(dirs[i] + " (shard " + ms[i].shard.str() + ") is incomplete: " + std::to_string(ms[i].blocks.size()) +
                 " of " + std::to_string(shard_blocks(nb, ms[i].shard).size()) + " blocks; resume it first");
    for (const auto& b : ms[i].blocks) {
      if (owner[b.id] >= 0)
        return bad("block " + std::to_string(b.id) + " is in both " + dirs[owner[b.id]] + " and " + dirs[i] +
                   " (overlapping shards " + ms[owner[b.id]].shard.str() + " and " + ms[i].shard.str() + ")");
      owner[b.id] = static_cast<int>(i);
    }
  }
  std::vector<std::uint64_t> missing;
  for (std::uint64_t b = 0; b < nb; ++b)
    if (owner[b] < 0) missing.push_back(b);
  if (!missing.empty()) {
    std::set<std::string> shards_missing;
    const std::uint64_t n = ms[0].shard.count;
    for (std::uint64_t b : missing) shards_missing.insert(std::to_string(b % n) + "/" + std::to_string(n));
    std::string list;
    for (const auto& s : shards_missing) list += (list.empty() ? "" : ", ") + s;
    return bad(std::to_string(missing.size()) + " of " + std::to_string(nb) + " blocks are in no input (first: block " +
               std::to_string(missing.front()) + "); missing shard(s) " + list + "?");
  }
  DirLock lock;
  if (std::string e = lock.acquire(out_dir, 0.0); !e.empty()) return bad(e);
  if (!dir_is_empty_or_absent(out_dir)) return bad("output directory " + out_dir + " exists and is not empty");
  std::error_code ec;
  fs::create_directories(fs::path(out_dir) / "blocks", ec);
  if (ec) {
    res.status = CampaignStatus::kIoError;
    res.message = "cannot create " + out_dir + "/blocks: " + ec.message();
    return res;
  }
  Manifest out;
  out.spec = spec;
  std::string bytes;
  for (const Attachment& a : spec.attachments) {  // the same bytes in every input (checked), copied once
    for (const std::string& d : dirs) {
      const std::string path = (fs::path(d) / a.name).string();
      if (!read_file(path, bytes)) return bad("cannot read " + path);
      if (exec::fnv1a64(bytes) != a.hash) return bad(path + " does not match its manifest (checksum)");
    }
    if (std::string e = write_file_atomic((fs::path(out_dir) / a.name).string(), bytes, durable); !e.empty()) {
      res.status = CampaignStatus::kIoError;
      res.message = e;
      return res;
    }
  }
  for (std::uint64_t b = 0; b < nb; ++b) {
    const std::size_t i = static_cast<std::size_t>(owner[b]);
    const auto& entry = *std::find_if(ms[i].blocks.begin(), ms[i].blocks.end(), [&](const auto& x) { return x.id == b; });
    if (!read_file(block_path(dirs[i], b), bytes)) return bad("cannot read " + block_path(dirs[i], b));
    if (std::string why = check_block(spec, entry, bytes); !why.empty()) return bad(block_path(dirs[i], b) + ": " + why);
    if (std::string e = write_file_atomic(block_path(out_dir, b), bytes, durable); !e.empty()) {
      res.status = CampaignStatus::kIoError;
      res.message = e;
      return res;
    }
    out.blocks.push_back(entry);
  }
  std::string e = write_file_atomic(manifest_path(out_dir), format_manifest(out), durable);
  if (e.empty()) e = finalize(out_dir, out, durable, finisher, res.summary);
  out.complete = true;
  if (e.empty()) e = write_file_atomic(manifest_path(out_dir), format_manifest(out), durable);
  if (!e.empty()) {
    res.status = CampaignStatus::kIoError;
    res.message = e;
    return res;
  }
  res.blocks_total = res.blocks_owned = res.blocks_done = nb;
  res.samples_owned = res.samples_done = spec.samples;
  res.status = CampaignStatus::kComplete;
  res.message = "merged " + std::to_string(dirs.size()) + " shard(s): " + std::to_string(spec.samples) + " samples in " + out_dir;
  return res;
}

}  // namespace ftstune::campaign
