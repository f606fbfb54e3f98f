// ftstune reproduce: the paper's study (both schemes, every (Δt, T) of the study, both
// couplings) beside Table 1; with --out, every run's files and the report.
// ftstune report: the report alone.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli/command.hpp"
#include "cli/format.hpp"
#include "cli/output.hpp"
#include "cli/outputs.hpp"
#include "cli/results.hpp"
#include "cli/paper_table.hpp"
#include "cli/report.hpp"
#include "cli/table.hpp"
#include "ftstune_version.hpp"
#include "verify/study.hpp"

namespace ftstune {
namespace fs = std::filesystem;
namespace {

struct ReproduceArgs {
  ProblemArgs problem;
  std::string out;
  std::string json;
  bool quiet = false;
};

/// One sentence per run against the paper's Table 1.
std::string comparison_line(const RunSummary& s, const PaperRow& p, bool& same) {
  std::ostringstream os;
  const std::string paper = paper_is_rounding(p.dV_max) ? "rounding" : "significant";
  const std::string ours = measured_class(s);
  same = paper == ours;
  os << "  " << (ours == "undetermined" ? "UNDETERMINED" : same ? "AGREES   " : "DISAGREES") << "  " << to_string(s.scheme) << ", " << to_string(s.coupling)
     << ", dt " << s.dt << ": paper dV_max " << sci(p.dV_max) << " (" << paper << "), measured " << sci(s.total.dV_max)
     << " (" << ours;
  if (ours == "significant" && paper == "significant") os << ", " << sci(s.total.dV_max / p.dV_max, 1) << " times the paper's";
  if (!s.result.ok()) os << " at step " << s.result.step << ": " << s.result.status.message();
  if (ours == "undetermined") os << ": " << s.total.why_undetermined();
  os << ")";
  if (s.result.ok() && ours == "significant")
    os << "; the largest increments come from " << (s.pos.dV_max > s.att.dV_max ? "V_pos" : "V_att");
  if (s.result.ok()) {
    if (s.settling_time)
      os << "; tracks (|b_err| < " << s.settle_tol << " m from t = " << fixed(*s.settling_time, 2) << " s)";
    else
      os << "; does NOT track within T (|b_err|_T = " << sci(s.final_position_error, 2) << " m, attitude error "
         << sci(s.final_attitude_error, 2) << " rad)";
  }
  if (s.result.ok() && ours == "rounding" && s.total.significant > 0)
    os << "; but " << s.total.significant
       << " increments are above the noise floor (genuine rises, below the run's rounding scale; `verify` has the claims)";
  os << "\n";
  return os.str();
}

std::string study_text(const Problem& base, const std::vector<StudyRollout>& study) {
  const std::string table_path = source_file("data/table1.csv");
  const std::vector<PaperRow> table1 = read_table1(table_path);
  std::ostringstream os;
  os << "ftstune " FTSTUNE_VERSION " reproduce: " << base.source << "\n"
     << "p = " << base.discrete.p << ", K = diag(" << base.discrete.K.transpose() << "), kp = " << base.discrete.kp
     << ", kl = " << base.discrete.kl << ", thrust " << to_string(base.options.thrust) << ", desired attitude "
     << to_string(base.options.desired_attitude) << ", continuous torque " << to_string(base.options.continuous_torque)
     << ", desired rates " << to_string(base.options.desired_rates) << "\n"
     << "dV_max (eq 97): max positive V_{k+1} - V_k, V = V_pos (35) + V_att (66).\n"
     << "dV/Vmax: dV_max over the run's largest V; the paper's 'machine precision' reading is dV/Vmax <= "
     << kRoundingFactor << " eps = " << sci(kRoundingFactor * kEps, 1)
     << ".\nsignif: increments above the noise floor nu_k + nu_k+1, the precision V can be computed to at those steps "
        "(docs/verification.md).\n\n";
  const TextTable t({Column::left_aligned("scheme", 10), Column::left_aligned("coupling", 14),
                     Column::right_aligned("dt", 5), Column::right_aligned("T", 5), Column::left_aligned("status", 9),
                     Column::right_aligned("dV_max", 11), Column::right_aligned("paper", 11),
                     Column::right_aligned("dV/Vmax", 9), Column::right_aligned("dV_pos", 11),
                     Column::right_aligned("dV_att", 11), Column::right_aligned("dV_l", 11),
                     Column::right_aligned("signif", 6), Column::right_aligned("|b_err|_T", 10),
                     Column::right_aligned("att_err_T", 10), Column::right_aligned("settle", 7),
                     Column::right_aligned("max_f", 7), Column::right_aligned("max_tau", 7)});
  os << t.header();
  for (const StudyRollout& r : study) {
    const RunSummary& s = r.summary;
    const PaperRow* p = find_paper_row(table1, s.scheme, s.dt, s.tf);
    os << t.row({to_string(s.scheme), to_string(s.coupling), gen(s.dt), gen(s.tf), status_cell(s.result), s.total.determined() ? sci(s.total.dV_max) : "undetermined",
                 p ? sci(p->dV_max) : "-", sci(s.total.V_max > 0 ? s.total.dV_max / s.total.V_max : 0.0, 1),
                 sci(s.pos.dV_max), sci(s.att.dV_max), sci(s.l.dV_max), std::to_string(s.total.significant),
                 sci(s.final_position_error, 2), sci(s.final_attitude_error, 2),
                 s.settling_time ? fixed(*s.settling_time, 2) : "-", fixed(s.max_thrust, 1), fixed(s.max_torque, 2)});
  }
  if (!is_paper_study(base, table1)) {
    os << "\nNot the paper's study (section 8's helix on one of its (dt, T)): no comparison with the paper's table.\n";
    return os.str();
  }
  os << "\nAgainst the paper's Table 1 (" << table_path << "):\n";
  int agree = 0, disagree = 0, undetermined = 0;
  for (const StudyRollout& r : study) {
    const PaperRow* p = find_paper_row(table1, r.summary.scheme, r.summary.dt, r.summary.tf);
    if (!p) continue;
    bool same = false;
    os << comparison_line(r.summary, *p, same);
    if (measured_class(r.summary) == "undetermined") ++undetermined;
    else (same ? agree : disagree)++;
  }
  os << "  " << agree << " of " << (agree + disagree)
     << (undetermined ? " determined (" + std::to_string(undetermined) + " undetermined)" : std::string())
     << " runs agree with the paper's reading (rounding level for the discrete scheme, significant for the sampled "
        "continuous one).\n";
  for (Coupling coupling : {Coupling::underactuated, Coupling::fully_actuated}) {
    std::vector<const RunSummary*> cont;
    for (const StudyRollout& r : study)
      if (r.summary.scheme == Scheme::continuous && r.summary.coupling == coupling) cont.push_back(&r.summary);
    std::sort(cont.begin(), cont.end(), [](auto* x, auto* y) { return x->dt < y->dt; });
    bool grows = cont.size() > 1;
    for (size_t i = 1; i < cont.size(); ++i)
      grows = grows && cont[i]->total.dV_max > cont[i - 1]->total.dV_max && cont[i]->result.ok();
    os << "  Continuous scheme, " << to_string(coupling) << ": dV_max "
       << (grows ? "grows with dt, as in Table 1" : "does NOT grow monotonically with dt (Table 1 says it does)") << ".\n";
  }
  return os.str();
}

/// Each run's trajectory.csv and summary.json under DIR/runs/<scheme>_<coupling>_dt<dt>_T<T>/.
void write_runs(const std::vector<StudyRollout>& study, const std::string& out, Outputs& outputs) {
  for (const StudyRollout& r : study) {
    const std::string name = std::string(to_string(r.scheme)) + "_" + to_string(r.pb.options.coupling) + "_dt" +
                             gen(r.pb.scenario.dt) + "_T" + gen(r.pb.scenario.tf);
    const fs::path dir = fs::path(out) / "runs" / name;
    nlohmann::json j = run_json(r.summary);
    j.update(record_json(r.pb));
    outputs.put((dir / "trajectory.csv").string(), trajectory_csv(r.ws, r.res.rows));
    outputs.put((dir / "summary.json").string(), j.dump(2) + "\n");
  }
  std::cout << "wrote each run's trajectory.csv and summary.json under " << (fs::path(out) / "runs").string() << "\n";
}

/// 1 (with the reason on stderr) when a run of the study has no verdict: a non-finite V or
/// noise floor is never read as rounding or significant.
int undetermined_exit(const std::vector<StudyRollout>& study) {
  int rc = 0;
  for (const StudyRollout& r : study)
    if (r.res.ok() && !r.summary.total.determined()) {
      std::cerr << "ftstune: UNDETERMINED: " << to_string(r.scheme) << ", " << to_string(r.pb.options.coupling) << ", dt "
                << gen(r.pb.scenario.dt) << ": " << r.summary.total.why_undetermined() << "\n";
      rc = 1;
    }
  return rc;
}

/// [report]'s settings the report uses after the study, checked before it (exit 2 at once).
void check_report_settings(const ProblemFile& pf) {
  const std::string& o = pf.report ? pf.report->tune_optimizer : ReportSettings{}.tune_optimizer;
  if (const std::string rule = optimizer_rule(o); !rule.empty())
    throw ProblemError(shorten(pf.problem.source) + ": report.tune_optimizer: " + rule);
}

int run_reproduce(const ReproduceArgs& a) {
  Outputs outputs("reproduce");
  const ProblemFile pf = load_problem_file(a.problem);
  outputs.file(a.json);
  outputs.directory(a.out);
  if (!a.out.empty()) check_report_settings(pf);
  const std::vector<StudyRollout> study = run_study(pf.problem, a.quiet);
  const std::string text = study_text(pf.problem, study);
  std::cout << text;
  if (!a.json.empty()) outputs.stage(a.json, json_text(study_json(study), pf.problem));
  int rc = 0;
  if (!a.out.empty()) {
    write_runs(study, a.out, outputs);
    rc = make_report(pf, study, text, a.out, a.quiet, outputs);
  }
  outputs.commit(rc == 0 ? "complete" : "complete, but gnuplot failed on some figures (see report.md)");
  if (!a.json.empty()) std::cout << "wrote " << a.json << "\n";
  return std::max(rc, undetermined_exit(study));
}

struct ReportArgs {
  ProblemArgs problem;
  std::string out = "results/report";
  bool quiet = false;
};

int run_report(const ReportArgs& a) {
  Outputs outputs("report");
  const ProblemFile pf = load_problem_file(a.problem);
  outputs.directory(a.out);
  check_report_settings(pf);
  const std::vector<StudyRollout> study = run_study(pf.problem, a.quiet);
  const int rc = make_report(pf, study, study_text(pf.problem, study), a.out, a.quiet, outputs);
  outputs.commit(rc == 0 ? "complete" : "complete, but gnuplot failed on some figures (see report.md)");
  return std::max(rc, undetermined_exit(study));
}

}  // namespace

void add_reproduce(CLI::App& app, Commands& c) {
  auto a = std::make_shared<ReproduceArgs>();
  auto* cmd = app.add_subcommand(
      "reproduce", "the paper's study: both schemes, every (dt, T) of the study, both couplings, beside Table 1");
  add_problem_options(cmd, a->problem, true);
  cmd->add_option("--out", a->out,
                  "directory for each run's trajectory and summary, and the report (figures, report.md)");
  cmd->add_option("--json", a->json, "write the runs as JSON");
  cmd->add_flag("--quiet", a->quiet, "no progress lines on stderr");
  c.add(cmd, [a] { return run_reproduce(*a); });

  auto r = std::make_shared<ReportArgs>();
  auto* rep = app.add_subcommand("report", "the paper's study as figures (gnuplot) and report.md");
  add_problem_options(rep, r->problem, true);
  rep->add_option("--out", r->out, "report directory (default results/report)");
  rep->add_flag("--quiet", r->quiet, "no progress lines on stderr");
  c.add(rep, [r] { return run_report(*r); });
}

}  // namespace ftstune
