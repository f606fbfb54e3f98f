#pragma once
// ftstune report: the paper's study as figures and a report a researcher can open.
// Computing (compute_report: the tuning, the verification on both plants, the tolerance of
// eq (82), with the problem's [report] settings) is separate from writing (write_report:
// data/*.csv, figures/*.gp and their PNG/SVG when gnuplot is installed, report.md).

#include <optional>
#include <string>
#include <vector>

#include "cli/outputs.hpp"
#include "cli/problem_file.hpp"
#include "src/run_summary.hpp"
#include "tuning/tuner.hpp"
#include "verify/study.hpp"
#include "verify/tolerance.hpp"

namespace ftstune {

/// Everything the report shows beyond the study's own rollouts.
struct ReportData {
  TuneSpec tune;                      // what was tuned: the problem's [tune], or default_discrete_tuning
  std::string optimizer;              // and with which optimizer
  TuneResult tuned;
  Problem tuned_problem;              // the problem with the tuned gains (no [tune])
  RolloutWorkspace<double> tuned_ws;  // its rollout (the problem's scheme grid)
  RolloutResult tuned_res;
  RunSummary tuned_summary;
  std::vector<StudyVerification> verified;  // the study on the LGVI model and the CVODE plant
  ToleranceSettings tolerance_settings;
  ToleranceResult tolerance;                // eq (82) with the tuned gains
};

/// `progress` receives a line per stage (may be empty).
ReportData compute_report(const ProblemFile& pf, const std::vector<StudyRollout>& study,
                          const std::function<void(const std::string&)>& progress);

/// Writes the report into dir (each file recorded in `outputs`); `study_text` is what
/// reproduce printed (embedded in report.md). Returns the figures gnuplot failed on.
std::vector<std::string> write_report(const Problem& base, const std::vector<StudyRollout>& study,
                                      const ReportData& data, const std::string& study_text, const std::string& dir,
                                      const std::function<void(const std::string&)>& progress, Outputs& outputs);

/// compute_report then write_report, with progress on stderr unless quiet; says where it
/// wrote. Returns 0, or 1 when gnuplot failed on a figure (named on stderr).
int make_report(const ProblemFile& pf, const std::vector<StudyRollout>& study, const std::string& study_text,
                const std::string& dir, bool quiet, Outputs& outputs);

}  // namespace ftstune
