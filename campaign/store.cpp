// The campaign store: a run (fresh or resumed, one shard or all) and the merge of shards
// (campaign/store.hpp). Inside, failures are exceptions (InputError: the spec, the options or
// a directory refused; FileError: a file that cannot be read or written); run_campaign and
// merge_campaigns turn them into their result's status, since every MPI rank must get through
// the run collectively.

#include "campaign/store.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <set>
#include <stdexcept>

#include "campaign/dir_lock.hpp"
#include "src/atomic_file.hpp"
#include "src/errors.hpp"

namespace ftstune::campaign {

namespace fs = std::filesystem;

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

void write_attachments(const std::string& dir, const CampaignSpec& spec, bool durable) {
  for (const Attachment& a : spec.attachments) write_file_atomic((fs::path(dir) / a.name).string(), a.text, durable);
}

}  // namespace

std::string campaign_dir_refusal(const std::string& dir, bool resume) {
  std::error_code ec;
  if (!fs::exists(manifest_path(dir), ec)) {
    // not a campaign: never start one over what the tool did not write (a resume included)
    if (!dir_is_empty_or_absent(dir))
      return dir + " exists, is not empty and holds no campaign (" + kManifestName + ")" +
             (resume ? ": nothing to resume there, and nothing in it was touched"
                     : "; choose an empty or new output directory");
    return "";
  }
  if (!resume)
    return dir + " already holds a campaign (" + kManifestName +
           "); pass --resume to continue it, or choose another output directory";
  return "";
}

namespace {

/// The blocks already complete in a campaign directory being resumed (its manifest must be
/// this campaign's, this shard's): those whose file matches the manifest; the others count as
/// rejected (recomputed). A fresh run: DIR must be absent or empty. Throws InputError.
std::map<std::uint64_t, Manifest::Block> completed_blocks(const CampaignSpec& spec, const std::string& dir,
                                                          const CampaignOptions& options, std::uint64_t& rejected) {
  std::map<std::uint64_t, Manifest::Block> done;
  std::error_code ec;
  const std::string mpath = manifest_path(dir);
  if (const std::string why = campaign_dir_refusal(dir, options.resume); !why.empty()) throw InputError(why);
  if (!fs::exists(mpath, ec)) return done;
  const Manifest old = read_manifest(dir);
  if (std::string why = spec_mismatch(old.spec, spec); !why.empty())
    throw InputError("cannot resume " + dir + ": it is another campaign (differs in " + why + ")");
  if (!(old.shard == options.shard))
    throw InputError("cannot resume " + dir + ": it holds shard " + old.shard.str() + ", not " + options.shard.str());
  // a killed run's unfinished temporaries (AtomicFile's NAME.tmp-PID): the directory lock is
  // held, so no writer of them is alive; they go, as a run that finished leaves none
  for (const fs::path& folder : {fs::path(dir), fs::path(dir) / "blocks"})
    for (const auto& e : fs::directory_iterator(folder, ec)) {
      const std::string name = e.path().filename().string();
      const size_t at = name.rfind(".tmp-");
      if (at != std::string::npos && at + 5 < name.size() &&
          name.find_first_not_of("0123456789", at + 5) == std::string::npos && e.is_regular_file(ec))
        fs::remove(e.path(), ec);
    }
  std::string bytes;
  for (const auto& b : old.blocks) {
    if (try_read_file(block_path(dir, b.id), bytes) && check_block(spec, b, bytes).empty()) done.emplace(b.id, b);
    else ++rejected;
  }
  return done;
}

/// The owned blocks not done yet, as index ranges (consecutive blocks joined); `before`: the
/// samples of the owned blocks already done.
std::vector<exec::IndexRange> work_list(const CampaignSpec& spec, const std::vector<std::uint64_t>& owned,
                                        const std::map<std::uint64_t, Manifest::Block>& done, std::uint64_t& before) {
  std::vector<exec::IndexRange> work;
  before = 0;
  for (std::uint64_t b : owned) {
    if (done.count(b)) {
      before += block_samples(spec, b);
      continue;
    }
    const exec::IndexRange r{block_first(spec, b), block_first(spec, b) + block_samples(spec, b)};
    if (!work.empty() && work.back().end == r.begin) work.back().end = r.end;
    else work.push_back(r);
  }
  return work;
}

/// The writer of a run: fills one block at a time from the records delivered in index order,
/// commits it, and rewrites the manifest at most every manifest_interval_s. A file that
/// cannot be written is kept as `error` (the run then stops: should_stop), never thrown
/// through the executor.
class BlockWriter {
 public:
  BlockWriter(const CampaignSpec& spec, const std::string& dir, const CampaignOptions& options, Manifest& man,
              std::map<std::uint64_t, Manifest::Block>& done)
      : spec_(spec), dir_(dir), options_(options), man_(man), done_(done) {}

  std::string error;
  std::uint64_t samples_computed = 0;

  /// Writes the manifest listing the blocks done; throws FileError.
  void write_manifest(bool complete) {
    man_.blocks.clear();
    for (const auto& [id, b] : done_) man_.blocks.push_back(b);
    man_.complete = complete;
    write_file_atomic(manifest_path(dir_), format_manifest(man_), options_.durable);
  }
  /// write_manifest, keeping a failure in `error` (the first one).
  void save_manifest(bool complete) {
    try {
      write_manifest(complete);
    } catch (const FileError& e) {
      if (error.empty()) error = e.what();
    }
  }

  void take(std::uint64_t index, const exec::Record& rec) {
    if (!error.empty()) return;
    const std::uint64_t b = index / spec_.block_size;
    if (b != block_) {
      block_ = b;
      have_ = 0;
      count_ = block_samples(spec_, b);
      buf_ = block_header(b, block_first(spec_, b), count_);
    }
    if (index != block_first(spec_, b) + have_) {
      error = "internal error: sample " + std::to_string(index) + " delivered out of order";
      return;
    }
    exec::append_record(buf_, index, rec);
    if (++have_ < count_) return;
    try {
      write_file_atomic(block_path(dir_, b), buf_, options_.durable);
    } catch (const FileError& e) {
      error = e.what();
      return;
    }
    done_.emplace(b, Manifest::Block{b, count_, buf_.size(), exec::fnv1a64(buf_)});
    samples_computed += count_;
    block_ = UINT64_MAX;
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_manifest_).count() >= options_.manifest_interval_s) {
      last_manifest_ = now;
      save_manifest(false);
    }
  }

 private:
  const CampaignSpec& spec_;
  const std::string& dir_;
  const CampaignOptions& options_;
  Manifest& man_;
  std::map<std::uint64_t, Manifest::Block>& done_;
  std::string buf_;
  std::uint64_t block_ = UINT64_MAX, have_ = 0, count_ = 0;
  std::chrono::steady_clock::time_point last_manifest_ = std::chrono::steady_clock::now();
};

}  // namespace

namespace {

/// After the executor's run: the manifest saved, and the run's status: an I/O error, an
/// interruption or failure (resumable), a complete shard, or the campaign complete with its
/// outputs (finalize) and a complete manifest.
CampaignResult conclude(const CampaignSpec& spec, const std::string& dir, const CampaignOptions& options,
                        Manifest& man, const std::map<std::uint64_t, Manifest::Block>& done, std::size_t owned,
                        BlockWriter& writer, CampaignResult res) {
  res.samples_computed = writer.samples_computed;
  const bool all_done = done.size() == owned;
  res.blocks_done = done.size();
  res.samples_done = 0;
  for (const auto& [id, b] : done) res.samples_done += b.samples;
  writer.save_manifest(all_done && options.shard.count > 1);
  const std::string progress = std::to_string(res.blocks_done) + " of " + std::to_string(res.blocks_owned) +
                               " blocks (" + std::to_string(res.samples_done) + " of " +
                               std::to_string(res.samples_owned) + " samples) are complete in " + dir;
  if (!writer.error.empty()) {
    res.status = CampaignStatus::kIoError;
    res.message = writer.error + "; " + progress;
    return res;
  }
  if (!all_done || !res.exec.ok()) {
    res.status = res.exec.ok() ? CampaignStatus::kInterrupted : from_exec(res.exec.status);
    res.message = res.exec.message + "; " + progress +
                  (res.status == CampaignStatus::kSampleFailed ? "" : "; rerun with --resume to continue");
    return res;
  }
  if (options.shard.count > 1) {
    res.status = CampaignStatus::kShardComplete;
    res.message = "shard " + options.shard.str() + " complete: " + progress + "; merge the shards for the outputs";
    return res;
  }
  try {
    finalize(dir, man, options.durable, options.finisher, res.summary);
    writer.write_manifest(true);
  } catch (const FileError& e) {  // a damaged block, a file that cannot be written
    res.status = CampaignStatus::kIoError;
    res.message = e.what();
    return res;
  }
  res.status = CampaignStatus::kComplete;
  res.message = "complete: " + std::to_string(spec.samples) + " samples in " + dir;
  return res;
}

}  // namespace

CampaignResult run_campaign(const CampaignSpec& spec, const exec::SampleFn& f, const std::string& dir,
                            exec::Executor& executor, const CampaignOptions& options) {
  CampaignResult res;
  const exec::SampleFn checked = [&spec, &f](std::uint64_t i) {
    exec::Record r = f(i);
    if (std::string why = check_record(spec, r); !why.empty())
      throw std::logic_error("invalid record for sample " + std::to_string(i) + ": " + why);
    return r;
  };
  const exec::SinkFn no_sink = [](std::uint64_t, exec::Record&&) {};
  exec::ExecOptions eo = options.exec;
  if (eo.group.on())  // the same check on grouped records (a throw: the executor asks `checked`)
    eo.group.run = [&spec, g = eo.group.run](std::uint64_t begin, std::uint64_t n, exec::Record* out) {
      g(begin, n, out);
      for (std::uint64_t j = 0; j < n; ++j)
        if (!check_record(spec, out[j]).empty()) throw std::logic_error("invalid record");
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

  // ---- the directory: fresh, or resumed from its manifest ----
  DirLock lock;
  Manifest man;
  man.spec = spec;
  man.shard = options.shard;
  std::map<std::uint64_t, Manifest::Block> done;
  std::vector<std::uint64_t> owned;
  BlockWriter writer(spec, dir, options, man, done);
  try {
    if (std::string why = check_spec(spec); !why.empty()) throw InputError("campaign: " + why);
    if (options.shard.count == 0 || options.shard.index >= options.shard.count)
      throw InputError("shard must be I/N with 0 <= I < N");
    res.blocks_total = block_count(spec);
    owned = shard_blocks(res.blocks_total, options.shard);
    res.blocks_owned = owned.size();
    for (std::uint64_t b : owned) res.samples_owned += block_samples(spec, b);
    lock.acquire(dir, options.lock_wait_s);
    done = completed_blocks(spec, dir, options, res.blocks_rejected);
    std::error_code ec;
    fs::create_directories(fs::path(dir) / "blocks", ec);
    if (ec) throw FileError("cannot create " + dir + "/blocks: " + ec.message());
    writer.write_manifest(false);
    write_attachments(dir, spec, options.durable);
  } catch (const InputError& e) {
    return refuse(CampaignStatus::kBadInput, e.what());
  } catch (const FileError& e) {
    return refuse(CampaignStatus::kIoError, e.what());
  }

  std::uint64_t before = 0;
  const std::vector<exec::IndexRange> work = work_list(spec, owned, done, before);
  const exec::SinkFn sink = [&](std::uint64_t index, exec::Record&& rec) { writer.take(index, rec); };
  const auto user_should_stop = eo.should_stop;
  eo.should_stop = [&]() { return !writer.error.empty() || (user_should_stop && user_should_stop()); };
  eo.on_stop = [&]() {  // save what is complete before waiting for anything
    if (writer.error.empty()) writer.save_manifest(false);
  };
  eo.on_progress = [&](std::uint64_t delivered) {
    if (options.on_progress) options.on_progress(delivered, before, res.samples_owned);
  };

  res.exec = executor.run(work, checked, sink, eo);

  return conclude(spec, dir, options, man, done, owned.size(), writer, std::move(res));
}

// ---------- merge ----------

namespace {

/// The manifests of the shard directories: one campaign, every shard complete, every block in
/// exactly one of them (owner[b]: the input holding block b). Throws InputError naming what
/// is wrong.
std::vector<Manifest> shard_manifests(const std::vector<std::string>& dirs, std::vector<int>& owner) {
  if (dirs.empty()) throw InputError("no shard directories given");
  std::vector<Manifest> ms;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    ms.push_back(read_manifest(dirs[i]));
    if (i > 0)
      if (std::string why = spec_mismatch(ms[0].spec, ms[i].spec); !why.empty())
        throw InputError(dirs[i] + " is not the same campaign as " + dirs[0] + " (differs in " + why + ")");
  }
  const std::uint64_t nb = block_count(ms[0].spec);
  owner.assign(static_cast<std::size_t>(nb), -1);
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    if (!ms[i].complete)
      throw InputError(dirs[i] + " (shard " + ms[i].shard.str() + ") is incomplete: " +
                       std::to_string(ms[i].blocks.size()) + " of " +
                       std::to_string(shard_blocks(nb, ms[i].shard).size()) + " blocks; resume it first");
    for (const auto& b : ms[i].blocks) {
      if (owner[b.id] >= 0)
        throw InputError("block " + std::to_string(b.id) + " is in both " + dirs[owner[b.id]] + " and " + dirs[i] +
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
    throw InputError(std::to_string(missing.size()) + " of " + std::to_string(nb) + " blocks are in no input (first: block " +
                     std::to_string(missing.front()) + "); missing shard(s) " + list + "?");
  }
  return ms;
}

/// Reads `path`, which an input must hold; throws InputError naming it.
std::string input_file(const std::string& path) {
  std::string bytes;
  const std::string why = read_file_reason(path, bytes, kMaxInputFileBytes);  // a FIFO is refused, never waited on
  if (!why.empty()) throw InputError("cannot read " + path + " (" + why + ")");
  return bytes;
}

}  // namespace

CampaignResult merge_campaigns(const std::vector<std::string>& dirs, const std::string& out_dir, bool durable,
                               const Finisher& finisher) {
  CampaignResult res;
  try {
    if (!dir_is_empty_or_absent(out_dir)) throw InputError("output directory " + out_dir + " exists and is not empty");
    std::vector<int> owner;
    const std::vector<Manifest> ms = shard_manifests(dirs, owner);
    const CampaignSpec& spec = ms[0].spec;
    const std::uint64_t nb = block_count(spec);
    DirLock lock;
    lock.acquire(out_dir, 0.0);
    if (!dir_is_empty_or_absent(out_dir)) throw InputError("output directory " + out_dir + " exists and is not empty");
    std::error_code ec;
    fs::create_directories(fs::path(out_dir) / "blocks", ec);
    if (ec) throw FileError("cannot create " + out_dir + "/blocks: " + ec.message());
    Manifest out;
    out.spec = spec;
    for (const Attachment& a : spec.attachments) {  // the same bytes in every input (checked), copied once
      std::string bytes;
      for (const std::string& d : dirs) {
        const std::string path = (fs::path(d) / a.name).string();
        bytes = input_file(path);
        if (exec::fnv1a64(bytes) != a.hash) throw InputError(path + " does not match its manifest (checksum)");
      }
      write_file_atomic((fs::path(out_dir) / a.name).string(), bytes, durable);
    }
    for (std::uint64_t b = 0; b < nb; ++b) {
      const std::size_t i = static_cast<std::size_t>(owner[b]);
      const auto& entry = *std::find_if(ms[i].blocks.begin(), ms[i].blocks.end(), [&](const auto& x) { return x.id == b; });
      const std::string bytes = input_file(block_path(dirs[i], b));
      if (std::string why = check_block(spec, entry, bytes); !why.empty())
        throw InputError(block_path(dirs[i], b) + ": " + why);
      write_file_atomic(block_path(out_dir, b), bytes, durable);
      out.blocks.push_back(entry);
    }
    write_file_atomic(manifest_path(out_dir), format_manifest(out), durable);
    finalize(out_dir, out, durable, finisher, res.summary);
    out.complete = true;
    write_file_atomic(manifest_path(out_dir), format_manifest(out), durable);
    res.blocks_total = res.blocks_owned = res.blocks_done = nb;
    res.samples_owned = res.samples_done = spec.samples;
    res.status = CampaignStatus::kComplete;
    res.message = "merged " + std::to_string(dirs.size()) + " shard(s): " + std::to_string(spec.samples) +
                  " samples in " + out_dir;
  } catch (const InputError& e) {
    res.status = CampaignStatus::kBadInput;
    res.message = std::string("merge: ") + e.what();
  } catch (const FileError& e) {
    res.status = CampaignStatus::kIoError;
    res.message = e.what();
  }
  return res;
}

}  // namespace ftstune::campaign
