#pragma once
// The identity of a campaign (what resume and merge compare), its summary's specification,
// its attachments and its shards.

#include <cstdint>
#include <string>
#include <vector>

namespace ftstune::campaign {

/// What the summary computes from the records.
struct SummarySpec {
  std::vector<std::string> criteria;  ///< names of exec::Record::fail_bits 0, 1, ... (at most 64)
  std::vector<std::string> figures;   ///< names of exec::Record::figures, in order
  std::vector<double> quantile_levels{0.0, 0.5, 0.9, 0.99, 0.999, 1.0};  ///< each in [0, 1]
  double confidence = 0.95;  ///< of the Clopper–Pearson intervals, in (0, 1)
};

/// A file of the campaign directory that is part of the campaign's identity (e.g. the
/// problem file the samples come from): written at the start, its FNV-1a in the manifest,
/// checked on resume and copied by merge.
struct Attachment {
  std::string name;        ///< a plain file name (no '/'), not one of the engine's
  std::string text;        ///< its bytes (empty when read from a manifest)
  std::uint64_t hash = 0;  ///< exec::fnv1a64(text): set by attachment(), read from a manifest
};
Attachment attachment(const std::string& name, const std::string& text);

/// The identity of a campaign: resume and merge refuse anything that differs in one field.
struct CampaignSpec {
  std::uint64_t samples = 0;        ///< N > 0
  std::uint64_t seed = 0;           ///< campaign seed (f derives sample_seed(seed, i) itself)
  std::uint64_t block_size = 1024;  ///< samples per block file (> 0): resume and shard unit
  std::string csv_header;           ///< first line of samples.csv, no line break
  std::string fingerprint;          ///< identifies f and its configuration (e.g. a version)
  SummarySpec summary;
  std::vector<Attachment> attachments;
};

/// Empty if the spec is valid, else the field and the rule it breaks.
std::string check_spec(const CampaignSpec& spec);
/// Empty if the two specs are the same campaign, else the first differing field.
std::string spec_mismatch(const CampaignSpec& a, const CampaignSpec& b);

std::uint64_t block_count(const CampaignSpec& s);
/// The first sample of block b, and the samples it holds.
std::uint64_t block_first(const CampaignSpec& s, std::uint64_t b);
std::uint64_t block_samples(const CampaignSpec& s, std::uint64_t b);

/// Shard I of N: the blocks B with B mod N == I.
struct Shard {
  std::uint64_t index = 0, count = 1;
  /// Parses "I/N" with 0 <= I < N; throws InputError naming `field` and the rule otherwise.
  static Shard parse(const std::string& text, const std::string& field = "shard");
  std::string str() const;
  bool operator==(const Shard& o) const { return index == o.index && count == o.count; }
};

/// A decimal unsigned 64-bit integer (digits only, no overflow); false otherwise.
bool parse_u64(const std::string& s, std::uint64_t& v);

/// The blocks of shard `shard` among `blocks` blocks: B mod N == I.
std::vector<std::uint64_t> shard_blocks(std::uint64_t blocks, const Shard& shard);

}  // namespace ftstune::campaign
