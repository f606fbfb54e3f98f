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

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "exec/executor.hpp"
#include "campaign/stats.hpp"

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

/// What the records of a whole campaign add up to (summary.json holds exactly this).
struct CampaignSummary {
  std::uint64_t samples = 0, failed = 0;          ///< failed: samples with any criterion failed
  std::vector<std::uint64_t> failures;            ///< per criterion
  ProportionInterval failure_probability;         ///< failed / samples, Clopper–Pearson
  std::vector<ProportionInterval> criteria;       ///< per criterion
  std::vector<std::vector<double>> quantiles;     ///< per figure, per quantile level (NaN: no value)
  std::vector<std::uint64_t> nan_values;          ///< per figure: NaN values left out of its quantiles
  std::vector<double> cdf_levels;                 ///< 0, 1/200, ..., 1
  std::vector<std::vector<double>> cdf;           ///< per figure: its type-7 quantiles at cdf_levels
};
inline constexpr int kCdfPoints = 200;

/// Outputs beyond samples.csv and summary.json, written by the caller when a campaign is
/// complete (a run or a merge) and before the manifest says so.
struct Finisher {
  /// Called for every record of the campaign, in index order, while samples.csv is written.
  std::function<void(std::uint64_t index, const exec::Record& record)> record;
  /// Called after samples.csv and summary.json are in place: writes further files into
  /// DIR (and must first remove what an earlier finalisation wrote); "" or the error.
  std::function<std::string(const std::string& dir, const CampaignSummary& summary)> write;
};

/// Shard I of N: the blocks B with B mod N == I.
struct Shard {
  std::uint64_t index = 0, count = 1;
  /// Parses "I/N" with 0 <= I < N; throws std::invalid_argument naming the rule otherwise.
  static Shard parse(const std::string& text);
  std::string str() const;
  bool operator==(const Shard& o) const { return index == o.index && count == o.count; }
};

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

/// Writes `bytes` to `path` through a temporary file (fsynced with its directory when
/// `durable`), renamed into place: for a Finisher's files. "" or the error.
std::string write_campaign_file(const std::string& path, const std::string& bytes, bool durable);

/// The blocks of shard `shard` among `blocks` blocks: B mod N == I.
std::vector<std::uint64_t> shard_blocks(std::uint64_t blocks, const Shard& shard);

// ---- lower level (exposed for tests) ----

/// The manifest: the identity, the shard, and each complete block's sample count and FNV-1a.
struct Manifest {
  CampaignSpec spec;
  Shard shard;
  struct Block {
    std::uint64_t id = 0, samples = 0, bytes = 0, hash = 0;
  };
  std::vector<Block> blocks;  ///< sorted by id
  bool complete = false;      ///< every block of the shard is listed (and, unsharded, outputs written)
};
std::string format_manifest(const Manifest& m);
/// Parses format_manifest's text; false with `error` naming the line otherwise.
bool parse_manifest(const std::string& text, Manifest& m, std::string& error);
/// The manifest of the campaign in `dir` (for a caller that must read an attachment before
/// merging, e.g. the problem file): false with `error` when there is none or it is damaged.
bool read_manifest(const std::string& dir, Manifest& m, std::string& error);
/// Empty if the two specs are the same campaign, else the first differing field.
std::string spec_mismatch(const CampaignSpec& a, const CampaignSpec& b);
/// Empty if the spec is valid, else the field and the rule.
std::string check_spec(const CampaignSpec& spec);
/// The summary of the records of a whole campaign: per-criterion failure counts, the samples
/// with any failure, and each figure's values in index order.
CampaignSummary summarize_records(const SummarySpec& spec, std::uint64_t samples,
                                  const std::vector<std::uint64_t>& fail_counts, std::uint64_t failed,
                                  const std::vector<std::vector<double>>& figures);
/// summary.json: {samples, seed, passed, failures {overall, per criterion},
/// failure_probability {estimate, lower, upper, confidence}, criteria {name: interval},
/// quantile_method, quantile_levels, quantiles {figure: {nan, values}}}.
std::string summary_json(const CampaignSpec& spec, const CampaignSummary& summary);

}  // namespace ftstune::campaign
