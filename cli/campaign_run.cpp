// The setup of ftstune campaign (cli/campaign_run.hpp), moved here from cmd_campaign.cpp.
#include "cli/campaign_run.hpp"

#include <unistd.h>

#include <cstdio>
#include <stdexcept>

#include "cli/command.hpp"
#include "cli/figures.hpp"

namespace ftstune {

using namespace ftstune::campaign;

exec::SampleFn CampaignSetup::sample_function() const {
  const CampaignModel* m = model.get();
  return [m](std::uint64_t i) { return m->evaluate(i); };
}

CampaignSetup prepare_campaign(ProblemFile pf, const CampaignRequest& a) {
  if (!pf.campaign) throw UsageError(pf.problem.source + ": no [campaign] section (see docs/campaign.md)");
  CampaignSetup s;
  s.pf = std::move(pf);
  CampaignSettings& cs = *s.pf.campaign;
  if (a.samples) cs.samples = *a.samples;
  if (a.seed) cs.seed = static_cast<std::uint64_t>(*a.seed);
  CampaignOptions& co = s.options;
  co.shard = Shard::parse(a.shard, "--shard");
  check_campaign_memory(cs.samples, co.shard.count == 1);
  s.model = std::make_unique<CampaignModel>(s.pf.problem, cs);
  const std::string problem_text = problem_file_toml(s.pf, {"The problem of a campaign (ftstune campaign)"});
  s.spec = s.model->spec(kCampaignFingerprint, {attachment(kCampaignProblemAttachment, problem_text)});
  s.report = std::make_unique<CampaignReport>(*s.model, std::vector<std::string>{kCampaignWorstHeader});
  co.resume = a.resume;
  co.durable = a.durable;
  co.manifest_interval_s = a.manifest_interval_s;
  co.finisher = finisher_with_figures(*s.report, co.durable, a.figures, s.figures_failed);
  s.model->set_lanes(a.lanes);  // a bad FTSTUNE_SIMD_ISA: UsageError naming it (--no-simd flies without)
  if (const int w = s.model->group_width()) {
    const CampaignModel* m = s.model.get();
    co.exec.group.width = static_cast<std::uint64_t>(w);
    co.exec.group.run = [m](std::uint64_t begin, std::uint64_t n, exec::Record* out) { m->evaluate_group(begin, n, out); };
  }
  return s;
}

void check_campaign_memory(std::uint64_t samples, bool finishes) {
  if (!finishes) return;  // a shard writes blocks only; its merge checks again
  // the summary holds every sample's figures (6 doubles) for the quantiles, and the manifest a
  // line per block: about 56 bytes a sample, against the machine's physical memory
  const double need = 56.0 * static_cast<double>(samples);
  const double have = static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGE_SIZE));
  if (have > 0 && need > 0.8 * have) {
    char msg[400];
    std::snprintf(msg, sizeof msg,
                  "campaign.samples = %llu: the summary needs about %.1f GiB (56 bytes a sample for the quantiles), "
                  "more than 80 %% of this machine's %.1f GiB: run it in shards (--shard I/N) on machines that "
                  "can merge them, or take fewer samples",
                  static_cast<unsigned long long>(samples), need / 1073741824.0, have / 1073741824.0);
    throw UsageError(msg);
  }
}

campaign::Finisher finisher_with_figures(campaign::CampaignReport& report, bool durable, bool figures,
                                         std::shared_ptr<int> failed) {
  campaign::Finisher f = report.finisher(durable);
  if (!figures) return f;
  const std::vector<campaign::FailureAxis> axes = report.axes();
  f.write = [write = f.write, axes, failed](const std::string& dir, const campaign::CampaignSummary& summary) {
    write(dir, summary);
    *failed = draw_campaign_figures(dir, axes);
  };
  return f;
}

std::string CampaignSetup::engine() const {
  if (const int w = model->group_width()) return "SIMD lanes: " + std::to_string(w);
  return "scalar rollouts";
}

}  // namespace ftstune
