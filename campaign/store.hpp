#pragma once
// A campaign on disk: samples 0..N−1 of a sample function, evaluated by any exec::Executor, kept
// in durable blocks with a manifest, resumable after SIGINT, SIGKILL or a lost rank,
// splittable into shards that merge into the same bytes, and summarised at the end.
//
// Directory layout (DIR):
//   .lock                empty; flock(2)ed by the process writing DIR
//   manifest.txt         what the campaign is and which blocks are complete (written last,
//                        atomically: temp file, fsync, rename); "state partial" until the
//                        outputs below are all in place, so a partial directory is
//                        recognisable
//   <attachments>        files of the spec written at the start (e.g. the problem file)
//   blocks/block-B.bin   samples [B·block_size, (B+1)·block_size) ∩ [0, N), encoded records
//   samples.csv          header + one row per sample, index order (complete runs only)
//   summary.json         counts, Clopper–Pearson bound, quantiles (complete runs only)
//   ...                  what a Finisher writes (complete runs only)
// Every file is a function of (spec, f) alone: no time, host, thread or rank count.
// The parts: the identity and shards (spec.hpp), manifest.txt (manifest.hpp), the blocks and
// the outputs made from them (blocks.hpp, summary.hpp), the directory lock (dir_lock.hpp);
// here the run and the merge.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "campaign/blocks.hpp"
#include "campaign/manifest.hpp"
#include "campaign/spec.hpp"
#include "campaign/summary.hpp"
#include "exec/executor.hpp"

namespace ftstune::campaign {

struct CampaignOptions {
  Shard shard;
  /// Continue the campaign in DIR (or start it if DIR has no manifest); without it DIR must
  /// be absent or empty.
  bool resume = false;
  /// fsync blocks, outputs and the manifest before renaming them (survives power loss, not
  /// only a killed process). Off only for tests that do not care.
  bool durable = true;
  /// The manifest is rewritten at most this often while running (and always at the end), so
  /// a SIGKILL loses at most this much finished work, which a resume recomputes.
  double manifest_interval_s = 1.0;
  /// DIR is locked (flock on DIR/.lock) while a run writes it; a second run waits this long
  /// for the lock, then fails with kBadInput.
  double lock_wait_s = 30.0;
  /// chunk, stop, should_stop as for exec::Executor::run (on_progress is set by the campaign).
  exec::ExecOptions exec;
  /// Called on the writer: samples done in this run, done before it, owned by this shard.
  std::function<void(std::uint64_t done, std::uint64_t before, std::uint64_t owned)> on_progress;
  /// Writes the further outputs of a complete (unsharded) campaign.
  Finisher finisher;
};

enum class CampaignStatus {
  kComplete,       ///< all samples done; samples.csv and summary.json written
  kShardComplete,  ///< every block of this shard done (merge the shards for the outputs)
  kInterrupted,    ///< stopped; completed blocks are kept, --resume continues
  kSampleFailed,   ///< the sample function threw (or returned an invalid record)
  kRankLost,       ///< an MPI rank went silent: completed blocks are kept; MPI_Abort next
  kBadInput,       ///< spec, options or DIR refused (message names the field and the rule)
  kIoError,        ///< a file could not be read or written
};
const char* to_string(CampaignStatus s);

struct CampaignResult {
  CampaignStatus status = CampaignStatus::kComplete;
  std::string message;
  std::uint64_t blocks_total = 0;     ///< blocks of the whole campaign
  std::uint64_t blocks_owned = 0;     ///< blocks of this shard
  std::uint64_t blocks_done = 0;      ///< of those, complete now
  std::uint64_t samples_owned = 0;    ///< samples of this shard
  std::uint64_t samples_done = 0;     ///< of those, in complete blocks now
  std::uint64_t samples_computed = 0; ///< evaluated and kept by this run
  std::uint64_t blocks_rejected = 0;  ///< listed in the manifest but corrupt: recomputed
  exec::ExecResult exec;
  CampaignSummary summary;            ///< with kComplete (on the writer)
  bool ok() const { return status == CampaignStatus::kComplete || status == CampaignStatus::kShardComplete; }
};

/// Why `dir` cannot take this run ("" when it can): not empty and not a campaign (with or
/// without resume), or a campaign without resume. run_campaign checks it again under the
/// lock; commands call it first, before they print or compute anything.
std::string campaign_dir_refusal(const std::string& dir, bool resume);

/// Runs (or resumes) the campaign in `dir` on `executor`; called by every process of the
/// executor (collective under MPI; only the writer touches files). Throws nothing.
CampaignResult run_campaign(const CampaignSpec& spec, const exec::SampleFn& f, const std::string& dir, exec::Executor& executor,
                            const CampaignOptions& options);

/// Combines shard directories (complete, same identity, together holding every block exactly
/// once) into `out_dir` (absent or empty), which then holds exactly the files of an unsharded
/// run: the same manifest, attachments, blocks, samples.csv, summary.json and what
/// `finisher` writes. Refuses overlapping, missing, incomplete or mismatched shards
/// (kBadInput, naming them).
CampaignResult merge_campaigns(const std::vector<std::string>& shard_dirs, const std::string& out_dir,
                               bool durable = true, const Finisher& finisher = {});

}  // namespace ftstune::campaign
