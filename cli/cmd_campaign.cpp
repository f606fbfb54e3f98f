// ftstune campaign: a Monte Carlo verification campaign over the population [campaign]
// describes, on this machine's threads, one shard of a job array (--shard I/N) or the ranks
// of an MPI job (mpirun -np P ftstune campaign ...); the same bytes in DIR for each.
// ftstune merge: the shards of one campaign into the directory of one unsharded run.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "campaign/model.hpp"
#include "campaign/progress.hpp"
#include "campaign/report.hpp"
#include "campaign/store.hpp"
#include "cli/campaign_run.hpp"
#include "cli/command.hpp"
#include "cli/figures.hpp"
#include "cli/format.hpp"
#include "cli/outputs.hpp"
#include "cli/parallel.hpp"
#include "ftstune_version.hpp"

namespace fs = std::filesystem;

namespace ftstune {
namespace {

using namespace ftstune::campaign;

struct CampaignArgs {
  ProblemArgs problem;
  std::string out, shard = "0/1";
  std::optional<long> samples;
  std::optional<std::int64_t> seed;
  ParallelOptions parallel;
  bool resume = false, progress = false, no_progress = false, no_fsync = false, no_simd = false;
  double lock_wait_s = 30;
  double manifest_interval_s = 1.0;
};

struct MergeArgs {
  std::vector<std::string> inputs;
  std::string out;
  bool no_fsync = false;
};

constexpr const char* kProblemAttachment = kCampaignProblemAttachment;
constexpr const char* kFingerprint = kCampaignFingerprint;
constexpr const char* kWorstHeader = kCampaignWorstHeader;

/// 0 complete, 1 sample or I/O failure, 2 bad input, 3 a rank lost, 128+signal stopped.
int exit_code(const CampaignResult& r) {
  switch (r.status) {
    case CampaignStatus::kComplete:
    case CampaignStatus::kShardComplete: return 0;
    case CampaignStatus::kInterrupted: return interrupt_signal().load() ? 128 + interrupt_signal().load() : 130;
    case CampaignStatus::kRankLost: return 3;
    case CampaignStatus::kBadInput: return 2;
    default: return 1;
  }
}

std::string interval_text(const ProportionInterval& p) {
  return sci(p.estimate, 3) + " [" + sci(p.lower, 3) + ", " + sci(p.upper, 3) + "] at " +
         fixed(100 * p.confidence, 1) + " % (two-sided Clopper-Pearson)";
}

/// What a complete campaign found, on stdout (the writer only).
void print_summary(const CampaignModel& model, const CampaignResult& r, const std::string& dir) {
  const CampaignSummary& s = r.summary;
  std::cout << "  " << s.samples << " samples, " << s.failed << " failed; failure probability "
            << interval_text(s.failure_probability) << "\n";
  for (std::size_t c = 0; c < model.criteria().size(); ++c)
    std::cout << "    " << model.criteria()[c] << ": " << s.failures[c] << " failed\n";
  const auto& fig = CampaignModel::figure_names();
  const auto& levels = SummarySpec{}.quantile_levels;
  for (int f : {kFinalPositionError, kFinalAttitudeError, kSettlingTime}) {
    std::cout << "    " << fig[f] << " quantiles";
    for (std::size_t q = 0; q < levels.size(); ++q)
      std::cout << (q ? ", " : " ") << gen(levels[q]) << ": " << sci(s.quantiles[f][q], 3);
    std::cout << (s.nan_values[f] ? " (" + std::to_string(s.nan_values[f]) + " without a value)" : "") << "\n";
  }
  if (const auto& claim = model.settings().max_failure_probability)
    std::cout << "  claim: failure probability <= " << sci(*claim, 3) << " with " << fixed(100 * s.failure_probability.confidence, 1)
              << " % confidence: "
              << (s.failure_probability.upper <= *claim ? "SHOWN (upper bound " : "NOT shown (upper bound ")
              << sci(s.failure_probability.upper, 3) << ")\n";
  std::cout << "  wrote " << (fs::path(dir) / "samples.csv").string() << ", summary.json, worst/, figures/data/\n";
}

int run(CampaignArgs a) {
  CampaignRequest req;
  req.samples = a.samples;
  req.seed = a.seed;
  req.shard = a.shard;
  req.resume = a.resume;
  req.durable = !a.no_fsync;
  req.manifest_interval_s = a.manifest_interval_s;
  req.lanes = !a.no_simd;
  CampaignSetup setup = prepare_campaign(load_problem_file(a.problem), req);  // cli/campaign_run.cpp
  const ProblemFile& pf = setup.pf;
  const CampaignSettings& cs = setup.settings();
  const std::unique_ptr<CampaignModel>& model = setup.model;
  CampaignOptions& co = setup.options;
  co.lock_wait_s = a.lock_wait_s;
  std::unique_ptr<exec::Executor> ex = make_executor(a.parallel);
  collective_check(*ex, [&] {
    check_output_directory(a.out);
    if (const std::string why = campaign_dir_refusal(a.out, a.resume); !why.empty()) throw UsageError(why);
  });
  const bool writer = ex->is_writer();

  const bool draw = writer && !a.no_progress && (a.progress || stderr_is_terminal());
  std::unique_ptr<ProgressBar> bar;
  co.on_progress = [&](std::uint64_t done, std::uint64_t before, std::uint64_t owned) {
    if (!bar) bar = std::make_unique<ProgressBar>(owned, before, draw);
    bar->update(done);
  };
  if (writer)
    std::cout << kFingerprint << " " << pf.problem.source << ": " << cs.samples << " samples, seed " << cs.seed << ", "
              << to_string(cs.scheme) << " scheme on " << to_string(cs.plant) << ", shard " << co.shard.str() << ", "
              << ex->describe() << ", " << setup.engine() << (a.resume ? ", resuming" : "") << std::endl;
  const CampaignResult r = run_campaign(setup.spec, setup.sample_function(), a.out, *ex, co);
  if (bar) bar->finish();
  const int code = exit_code(r);
  if (writer) {
    if (a.resume && r.ok())
      std::cout << "  resumed: " << r.samples_computed << " samples computed now, "
                << r.samples_done - r.samples_computed << " kept from before\n";
    if (r.blocks_rejected) std::cerr << "ftstune: " << r.blocks_rejected << " corrupt block(s) were recomputed\n";
    if (r.status == CampaignStatus::kComplete) {
      print_summary(*model, r, a.out);  // the figures were drawn before the manifest said complete
    } else if (r.status == CampaignStatus::kShardComplete)
      std::cout << "  shard " << co.shard.str() << " complete: " << r.samples_done << " samples in " << r.blocks_done
                << " blocks; combine the shards with ftstune merge DIR... --out DIR\n";
  }
  if (!r.ok()) {
    const std::string who = mpi_active() ? "rank " + std::to_string(mpi_rank()) + ": " : "";
    if (writer || r.status == CampaignStatus::kRankLost || r.exec.status == exec::ExecStatus::kRankLost)
      std::cerr << "ftstune: " << who << (code == 2 ? "error: " : "") << r.message
                << (r.status == CampaignStatus::kInterrupted || r.status == CampaignStatus::kRankLost
                        ? " (continue with --resume)"
                        : "")
                << "\n";
  }
  ex.reset();
  if (code == 3) abort_mpi(3);
  if (code == 0 && writer && *setup.figures_failed > 0) {
    std::cerr << "ftstune: the campaign is complete, but gnuplot failed on " << *setup.figures_failed
              << " figure(s) (exit 1, as report)\n";
    return 1;
  }  // MPI_Finalize would wait for the lost rank forever
  return code;
}

int run_merge(const MergeArgs& a) {
  read_manifest(a.inputs.front());  // a campaign directory (throws ProblemError naming what is wrong)
  const std::string problem = (fs::path(a.inputs.front()) / kProblemAttachment).string();
  const ProblemFile pf = load_problem_file(problem);
  if (!pf.campaign) throw UsageError(problem + ": no [campaign] section");
  check_campaign_memory(pf.campaign->samples, true);
  check_output_directory(a.out);
  std::unique_ptr<CampaignModel> model;
  model = std::make_unique<CampaignModel>(pf.problem, *pf.campaign);
  CampaignReport report(*model, {kWorstHeader});
  const auto failed = std::make_shared<int>(0);
  const CampaignResult r =
      merge_campaigns(a.inputs, a.out, !a.no_fsync, finisher_with_figures(report, !a.no_fsync, true, failed));
  if (r.status != CampaignStatus::kBadInput)  // a refusal prints only its error
    std::cout << kFingerprint << " merge: " << a.inputs.size() << " shard(s) into " << a.out << "\n";
  if (r.status == CampaignStatus::kComplete) {
    print_summary(*model, r, a.out);
  } else {
    std::cerr << "ftstune: " << (r.status == CampaignStatus::kBadInput ? "error: " : "") << r.message << "\n";
  }
  if (exit_code(r) == 0 && *failed > 0) {
    std::cerr << "ftstune: the merge is complete, but gnuplot failed on " << *failed << " figure(s) (exit 1, as report)\n";
    return 1;
  }
  return exit_code(r);
}

}  // namespace

void add_campaign(CLI::App& app, Commands& c) {
  auto a = std::make_shared<CampaignArgs>();
  auto* cmd = app.add_subcommand("campaign", "Monte Carlo verification over the [campaign] population, with "
                                             "Clopper-Pearson bounds (threads, --shard I/N, or mpirun)");
  add_problem_options(cmd, a->problem, false);
  cmd->add_option("--out", a->out, "campaign directory (blocks, manifest, samples.csv, summary.json, worst/, figures/)")
      ->required();
  cmd->add_option("--samples", a->samples, "number of samples (campaign.samples)")->check(integer_in(1, 1000000000000LL));
  cmd->add_option("--seed", a->seed, "campaign seed (campaign.seed; 0 .. 2^63 - 1)")
      ->check(integer_in(0, 9223372036854775807LL));
  add_parallel_options(cmd, a->parallel);  // --threads, --mpi, --rank-timeout (cli/parallel.hpp)
  cmd->add_option("--shard", a->shard, "I/N: only the blocks B with B mod N = I (a job array); merge the N shards");
  cmd->add_flag("--resume", a->resume, "continue the campaign in DIR (same bytes as an uninterrupted run)");
  cmd->add_flag("--progress", a->progress, "draw the progress bar on stderr even when it is not a terminal");
  cmd->add_flag("--no-progress", a->no_progress, "never draw the progress bar");
  cmd->add_option("--lock-wait", a->lock_wait_s, "seconds to wait for another run writing DIR to end (default 30)")
      ->check(finite_at_least(0));
  cmd->add_flag("--no-fsync", a->no_fsync, "do not fsync blocks and outputs (faster; a power loss may lose them)");
  cmd->add_flag("--no-simd", a->no_simd,
                "fly every sample through the scalar rollout (the same bytes as the SIMD lanes, which fly LGVI samples of the "
                "discrete scheme by default)");
  cmd->add_option("--manifest-interval", a->manifest_interval_s,
                  "rewrite the manifest at most this often (s): the finished work a SIGKILL may lose")
      ->check(finite_at_least(0));
  c.add(cmd, [a] { return run(*a); });

  auto m = std::make_shared<MergeArgs>();
  auto* mc = app.add_subcommand("merge", "combine the shards of one campaign (ftstune campaign --shard I/N)");
  mc->add_option("DIRS", m->inputs, "the shard directories")->required();
  mc->add_option("--out", m->out, "the merged campaign directory (absent or empty)")->required();
  mc->add_flag("--no-fsync", m->no_fsync, "do not fsync the outputs");
  c.add(mc, [m] { return run_merge(*m); });
}

}  // namespace ftstune
