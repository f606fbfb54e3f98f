#include "campaign/spec.hpp"

#include "campaign/manifest.hpp"
#include "campaign/stats.hpp"
#include "exec/record.hpp"
#include "src/errors.hpp"
#include "src/schema.hpp"

namespace ftstune::campaign {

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

std::uint64_t block_count(const CampaignSpec& s) { return (s.samples + s.block_size - 1) / s.block_size; }
std::uint64_t block_first(const CampaignSpec& s, std::uint64_t b) { return b * s.block_size; }
std::uint64_t block_samples(const CampaignSpec& s, std::uint64_t b) {
  return std::min(s.block_size, s.samples - block_first(s, b));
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

Shard Shard::parse(const std::string& text, const std::string& field) {
  const auto slash = text.find('/');
  Shard s;
  if (slash == std::string::npos || !parse_u64(text.substr(0, slash), s.index) ||
      !parse_u64(text.substr(slash + 1), s.count) || s.count == 0 || s.index >= s.count)
    throw InputError(field + ": must be I/N with integers 0 <= I < N, got '" + text + "'");
  return s;
}

std::string Shard::str() const { return std::to_string(index) + "/" + std::to_string(count); }

std::vector<std::uint64_t> shard_blocks(std::uint64_t blocks, const Shard& shard) {
  std::vector<std::uint64_t> out;
  for (std::uint64_t b = shard.index; b < blocks; b += shard.count) out.push_back(b);
  return out;
}

}  // namespace ftstune::campaign
