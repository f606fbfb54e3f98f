#pragma once
// The block files of a campaign directory (blocks/block-B.bin): a header (magic, block id,
// first sample, sample count) and the encoded records of samples [B·block_size, ...) in
// index order; and the outputs of a complete campaign made from them (samples.csv,
// summary.json, then what a Finisher writes).

#include <cstdint>
#include <functional>
#include <string>

#include "campaign/manifest.hpp"
#include "campaign/summary.hpp"
#include "exec/record.hpp"

namespace ftstune::campaign {

/// Outputs beyond samples.csv and summary.json, written by the caller when a campaign is
/// complete (a run or a merge) and before the manifest says so.
struct Finisher {
  /// Called for every record of the campaign, in index order, while samples.csv is written.
  std::function<void(std::uint64_t index, const exec::Record& record)> record;
  /// Called after samples.csv and summary.json are in place: writes further files into DIR
  /// (and must first remove what an earlier finalisation wrote); throws FileError.
  std::function<void(const std::string& dir, const CampaignSummary& summary)> write;
};

std::string block_path(const std::string& dir, std::uint64_t id);
/// The header of block `id` holding `count` samples from `first`.
std::string block_header(std::uint64_t id, std::uint64_t first, std::uint64_t count);
/// Empty if a block file's bytes match its manifest entry and the spec, else the reason.
std::string check_block(const CampaignSpec& spec, const Manifest::Block& b, const std::string& bytes);
/// Empty if a sample function's record fits the spec (a cheap structural check on the compute
/// thread), else the reason.
std::string check_record(const CampaignSpec& spec, const exec::Record& r);

/// Writes samples.csv and summary.json of the complete campaign in `dir` from its blocks
/// (verified again), then what the finisher writes; `summary` gets the summary. Throws
/// FileError for a block damaged since it was written and for a file that cannot be read or
/// written.
void finalize(const std::string& dir, const Manifest& m, bool durable, const Finisher& finisher, CampaignSummary& summary);

}  // namespace ftstune::campaign
