#pragma once
// Figures of the report: the CSV behind each figure and a gnuplot script that draws it
// (kept beside the images so a user can restyle it), and running gnuplot on them.

#include <string>
#include <vector>

#include "src/step_record.hpp"

namespace ftstune::campaign {
struct FailureAxis;
}

namespace ftstune {

struct Figure {
  std::string name, caption;  // figures/<name>.gp draws figures/<name>.png and .svg
};

/// The data behind the error and Lyapunov figures: one row per step.
std::string figure_csv(const RolloutWorkspace<double>& ws, long rows);
/// A gnuplot script drawing `body` once for PNG and once for SVG.
std::string gnuplot_script(const std::string& name, const std::string& body, int w = 1200, int h = 900);
/// The six panels of the paper's Fig 4 from data/<data>.
std::string errors_body(const std::string& data, const std::string& title);
/// V_k and |V_{k+1} − V_k| (decreases and increases) from data/<data>.
std::string lyapunov_body(const std::string& data, const std::string& title);

struct DrawResult {
  bool have_gnuplot = false;
  std::vector<std::string> failed;  // names whose script failed (figures/<name>.log kept)
};
/// Runs gnuplot (found on PATH, started without a shell) on <name>.gp in `figures_dir` for
/// every figure; throws Interrupted when a signal arrives meanwhile.
DrawResult draw_figures(const std::string& figures_dir, const std::vector<Figure>& figures);

/// The images of a complete campaign in `dir`/figures from its figures/data/ (campaign/report.hpp):
/// cdf_final_position_error and cdf_settling_time (the empirical CDFs), failures_<axis> for each
/// axis (the failed fraction per bin with its Clopper–Pearson interval): a .gp script each,
/// drawn to .png and .svg by gnuplot when it is on PATH. Says on stdout what was drawn, on
/// stderr when gnuplot is absent or failed (the data and the scripts are kept). Returns the
/// number of figures gnuplot failed on (0 when all were drawn or gnuplot is absent); throws
/// Interrupted on a signal.
int draw_campaign_figures(const std::string& dir, const std::vector<campaign::FailureAxis>& axes);

}  // namespace ftstune
