#include "campaign/manifest.hpp"

#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "campaign/stats.hpp"
#include "src/atomic_file.hpp"
#include "src/errors.hpp"

namespace ftstune::campaign {
namespace fs = std::filesystem;

namespace {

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

bool parse_double(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

}  // namespace

std::string manifest_path(const std::string& dir) { return (fs::path(dir) / kManifestName).string(); }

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

// One branch per key of the format (a flat list, read top to bottom beside format_manifest),
// then the checks of the whole: longer than ~80 lines on purpose.
Manifest parse_manifest(const std::string& text) {
  Manifest m;
  m.spec.summary.quantile_levels.clear();
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  bool saw_end = false, saw_state = false;
  std::uint64_t blocks_declared = 0;
  auto fail = [&](const std::string& why) -> Manifest {
    throw ProblemError("manifest line " + std::to_string(lineno) + ": " + why);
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
      } catch (const InputError& e) {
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
  if (!saw_end || !saw_state) throw ProblemError("manifest is truncated (no 'state' or 'end' line)");
  if (std::string why = check_spec(m.spec); !why.empty()) throw ProblemError("manifest: " + why);
  if (blocks_declared != block_count(m.spec))
    throw ProblemError("manifest: 'blocks' disagrees with samples and block_size");
  for (const auto& b : m.blocks)
    if (b.id >= blocks_declared || b.id % m.shard.count != m.shard.index || b.samples != block_samples(m.spec, b.id))
      throw ProblemError("manifest: block " + std::to_string(b.id) + " does not belong to shard " + m.shard.str() +
                         " of this campaign");
  return m;
}

Manifest read_manifest(const std::string& dir) {
  const std::string path = manifest_path(dir);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw ProblemError(path + " does not exist: not a campaign directory");
  std::string text;
  const std::string why = read_file_reason(path, text, kMaxInputFileBytes);
  // a FIFO, device or folder in its place, or a read error (a link to /proc/self/mem): bad
  // input naming it, never waited on
  if (!why.empty()) throw ProblemError(path + ": cannot read (" + why + "): not a campaign manifest");
  try {
    return parse_manifest(text);
  } catch (const ProblemError& e) {
    throw ProblemError(manifest_path(dir) + ": " + e.what());
  }
}

}  // namespace ftstune::campaign
