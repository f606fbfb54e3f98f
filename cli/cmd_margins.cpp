// ftstune margins: how far the vehicle may be from the model (mass, inertia, delay, lag)
// before the problem's gains stop tracking.
#include <iostream>
#include <memory>

#include "cli/command.hpp"
#include "cli/format.hpp"
#include "cli/output.hpp"
#include "cli/outputs.hpp"
#include "cli/table.hpp"
#include "ftstune_version.hpp"
#include "src/thread_pool.hpp"
#include "verify/margins.hpp"

namespace ftstune {
namespace {

struct MarginsArgs {
  ProblemArgs problem;
  std::string scheme = "discrete";
  std::string plant = "lgvi";
  double tol = 1e-2, tail = 0.2;
  int threads = 0;
  std::string json;
};

int run(const MarginsArgs& a) {
  const ProblemFile pf = load_problem_file(a.problem);
  Outputs out("margins");
  out.file(a.json);
  MarginSettings s;
  from_string(a.scheme, s.scheme);
  s.cvode = a.plant == "cvode";
  s.tol = a.tol;
  s.tail = a.tail;
  s.threads = thread_count(a.threads);
  std::vector<Margin> margins;
  margins = vehicle_margins(pf.problem, s);
  std::cout << "ftstune " FTSTUNE_VERSION " margins " << pf.problem.source << " (" << a.scheme << " scheme, " << a.plant
            << ", dt = " << pf.problem.scenario.dt << " s, T = " << pf.problem.scenario.tf << " s): tracks = ok and "
            << "|b - b_d| < " << s.tol << " m over the last " << 100 * s.tail << "% of T\n\n";
  const TextTable t({Column::left_aligned("deviation", 28), Column::right_aligned("nominal", 10),
                     Column::right_aligned("still tracks", 13), Column::right_aligned("fails at", 10),
                     Column::left_aligned("unit", 6), Column::right_aligned("|b_err|_T there", 16),
                     Column::left_aligned("note", 0)});
  std::cout << t.header();
  nlohmann::json rows = nlohmann::json::array();
  for (const Margin& m : margins) {
    const std::string note = !m.bounded ? "tracks to the end of the search" : !m.monotone ? "NOT monotone below the limit" : "";
    std::cout << t.row({m.deviation, gen(m.nominal), gen(m.limit), m.bounded ? gen(m.first_failing) : "-", m.unit,
                        sci(m.error_at_limit, 2), note});
    rows.push_back({{"deviation", m.deviation}, {"unit", m.unit}, {"nominal", m.nominal}, {"limit", m.limit},
                    {"first_failing", m.bounded ? nlohmann::json(m.first_failing) : nlohmann::json(nullptr)},
                    {"error_at_limit", m.error_at_limit}, {"bounded", m.bounded}, {"monotone", m.monotone}});
  }
  std::cout << "\nEach limit is a bisection (the delay: a scan) on one parameter with the others at the model's; "
               "the worst case found, not a proof.\n";
  if (!a.json.empty())
    out.stage(a.json, json_text({{"margins", rows}, {"tol", s.tol}, {"tail", s.tail}, {"plant", a.plant},
                                 {"scheme", a.scheme}},
                                pf.problem));
  out.commit();
  if (!a.json.empty()) std::cout << "wrote " << a.json << "\n";
  return 0;
}

}  // namespace

void add_margins(CLI::App& app, Commands& c) {
  auto a = std::make_shared<MarginsArgs>();
  auto* cmd = app.add_subcommand("margins", "how far the vehicle may be from the model (mass, inertia, delay, lag) and still track");
  add_problem_options(cmd, a->problem, false);
  cmd->add_option("--scheme", a->scheme, "discrete | continuous")->check(CLI::IsMember(enum_choices<Scheme>()));
  cmd->add_option("--plant", a->plant, "lgvi | cvode (sampled-data)")->check(CLI::IsMember({"lgvi", "cvode"}));
  cmd->add_option("--tol", a->tol, "tracking tolerance on |b - b_d| (m)")->check(finite_above(0));
  cmd->add_option("--tail", a->tail, "fraction of T over which it must hold")->check(finite_above(0));
  cmd->add_option("--threads", a->threads, "threads (0: all cores; at most 4 x the cores)")->check(thread_range());
  cmd->add_option("--json", a->json, "write the margins as JSON");
  c.add(cmd, [a] { return run(*a); });
}

}  // namespace ftstune
