#include "cli/figures.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "campaign/report.hpp"
#include "cli/format.hpp"
#include "cli/process.hpp"
#include "src/atomic_file.hpp"
#include "src/errors.hpp"
#include "src/interrupt.hpp"
#include "ftstune_version.hpp"

namespace ftstune {
namespace fs = std::filesystem;

/// The data behind the error and Lyapunov figures: one row per step.
std::string figure_csv(const RolloutWorkspace<double>& ws, long rows) {
  std::string s =
      "t,pos_err,vel_err,omega_err,att_err,f,tau_norm,tau_x,tau_y,tau_z,V,dV_decrease,dV_increase,"
      "b_x,b_y,b_z,bd_x,bd_y,bd_z\n";
  for (long k = 0; k < rows; ++k) {
    const StepRecord<double>& r = ws.rows[k];
    const double dV = k + 1 < rows ? ws.rows[k + 1].V() - r.V() : 0.0;
    const double vals[] = {r.t,
                           (r.b - r.bd).norm(),
                           (r.v - r.vd).norm(),
                           r.omega.norm(),
                           r.att_err,
                           r.f,
                           r.tau.norm(),
                           r.tau(0),
                           r.tau(1),
                           r.tau(2),
                           r.V(),
                           dV < 0 ? -dV : NAN,
                           dV > 0 ? dV : NAN,
                           r.b(0),
                           r.b(1),
                           r.b(2),
                           r.bd(0),
                           r.bd(1),
                           r.bd(2)};
    for (size_t i = 0; i < sizeof vals / sizeof vals[0]; ++i) {
      if (i) s += ',';
      s += std::isnan(vals[i]) ? std::string("NaN") : g17(vals[i]);
    }
    s += '\n';
  }
  return s;
}

/// A gnuplot script drawing `body` once for PNG and once for SVG.
std::string gnuplot_script(const std::string& name, const std::string& body, int w, int h) {
  std::ostringstream os;
  os << "# " << name << ": written by ftstune " FTSTUNE_VERSION "; run `gnuplot " << name
     << ".gp` in this folder to redraw\n"
     << "set datafile separator ','\nset datafile missing 'NaN'\nset grid\n"
     << "do for [fmt in \"png svg\"] {\n"
     << "  if (fmt eq \"png\") { set terminal pngcairo size " << w << "," << h << " font ',10'; set output '" << name
     << ".png' } else { set terminal svg size " << w << "," << h << " font ',10' dynamic; set output '" << name
     << ".svg' }\n"
     << body << "  unset output\n}\n";
  return os.str();
}

std::string errors_body(const std::string& data, const std::string& title) {
  const std::string f = "'../data/" + data + "'";
  return "  set multiplot layout 3,2 title '" + title + "'\n"
         "  set logscale y\n  set format y '10^{%L}'\n"
         "  set xlabel 't (s)'\n"
         "  set title '(a) position error |b - b_d| (m)'\n  plot " + f + " every ::1 using 1:2 with lines lw 2 notitle\n"
         "  set title '(b) velocity error |v - v_d(t)| (m/s), against the analytic v_d'\n  plot " + f + " every ::1 using 1:3 with lines lw 2 notitle\n"
         "  set title '(c) angular velocity error |omega| (rad/s)'\n  plot " + f + " every ::1 using 1:4 with lines lw 2 notitle\n"
         "  set title '(d) attitude error angle, eq (96) (rad)'\n  plot " + f + " every ::1 using 1:5 with lines lw 2 notitle\n"
         "  unset logscale y\n  set format y '% h'\n"
         "  set title '(e) thrust f (N)'\n  plot " + f + " every ::1 using 1:6 with lines lw 2 notitle\n"
         "  set title '(f) torque (N m)'\n  plot " + f + " every ::1 using 1:8 with lines title 'tau_x', '' every ::1 using 1:9 with lines title 'tau_y', '' every ::1 using 1:10 with lines title 'tau_z'\n"
         "  unset multiplot\n";
}

std::string lyapunov_body(const std::string& data, const std::string& title) {
  const std::string f = "'../data/" + data + "'";
  return "  set multiplot layout 2,1 title '" + title + "'\n"
         "  set logscale y\n  set format y '10^{%L}'\n  set xlabel 't (s)'\n"
         "  set title 'V_k = V_{pos} (35) + V_{att} (66)'\n  plot " + f + " every ::1 using 1:11 with lines lw 2 notitle\n"
         "  set title '|V_{k+1} - V_k|: decreases (blue), increases (red, marked)'\n"
         "  plot " + f + " every ::1 using 1:12 with lines lc rgb '#1f77b4' title 'decrease', " + f +
         " every ::1 using 1:13 with points pt 7 ps 0.6 lc rgb '#d62728' title 'increase (dV > 0)'\n"
         "  unset multiplot\n";
}

DrawResult draw_figures(const std::string& figures_dir, const std::vector<Figure>& figures) {
  DrawResult r;
  const std::string gnuplot = find_program("gnuplot");
  r.have_gnuplot = !gnuplot.empty();
  if (!r.have_gnuplot) return r;
  std::error_code ec;
  const fs::path dir = fs::absolute(figures_dir);  // the child opens its log after changing directory
  for (const Figure& f : figures) {
    const std::string log = (dir / (f.name + ".log")).string();
    const int status = run_program(gnuplot, {"gnuplot", f.name + ".gp"}, dir.string(), log);
    throw_if_interrupted("drawing the figures");
    if (status != 0)
      r.failed.push_back(f.name);
    else
      fs::remove(log, ec);
  }
  return r;
}

namespace {
/// gnuplot's single-quoted string: a quote doubled.
std::string gp_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}
}  // namespace

int draw_campaign_figures(const std::string& dir, const std::vector<campaign::FailureAxis>& axes) {
  const fs::path figs = fs::path(dir) / "figures";
  std::vector<Figure> list;
  std::vector<std::pair<std::string, std::string>> scripts;
  // the CDFs from the quantile functions of cdf.csv: level (column 1) against each value
  const std::pair<const char*, int> cdfs[] = {{"final_position_error", 2}, {"settling_time", 4}};
  for (const auto& [name, col] : cdfs) {
    const std::string fig = std::string("cdf_") + name;
    const bool log = std::string(name) == "final_position_error";
    std::string label = name;  // gnuplot's enhanced text reads '_' as a subscript
    std::replace(label.begin(), label.end(), '_', ' ');
    const std::string body = std::string(log ? "  set logscale x\n  set format x '10^{%L}'\n" : "") +
                             "  set title 'empirical CDF of the " + label + " over the campaign'\n  set xlabel '" + label +
                             (log ? " (m)" : " (s)") + "'\n  set ylabel 'fraction of samples <= x'\n  set yrange [0:1]\n" +
                             "  plot 'data/cdf.csv' every ::1 using " + std::to_string(col) +
                             ":1 with lines lw 2 notitle\n" + (log ? "  unset logscale x\n  set format x\n" : "");
    scripts.push_back({fig, gnuplot_script(fig, body, 900, 650)});
    list.push_back({fig, std::string("CDF of ") + name});
  }
  // failures over each axis: the failed fraction per bin with its interval (lo, hi: columns 7, 8)
  for (const campaign::FailureAxis& ax : axes) {
    const std::string fig = "failures_" + ax.name, data = "'data/failures_" + ax.name + ".csv'";
    const std::string body = "  set title " + gp_quote("failed fraction over " + ax.label + " (Clopper-Pearson interval per bin)") +
                             "\n  set xlabel " + gp_quote(ax.label) +
                             "\n  set ylabel 'failed fraction'\n  set yrange [0:1]\n  plot " + data +
                             " every ::1 using 3:6:7:8 with yerrorbars pt 7 lw 1.5 title 'failed fraction', " + data +
                             " every ::1 using 3:6 with lines lw 1 notitle\n";
    scripts.push_back({fig, gnuplot_script(fig, body, 900, 650)});
    list.push_back({fig, "failures over " + ax.label});
  }
  std::error_code ec;
  fs::create_directories(figs, ec);
  for (const auto& [name, text] : scripts) {
    try {
      write_file_atomic((figs / (name + ".gp")).string(), text);
    } catch (const FileError& e) {  // the images are extra: the campaign's outputs are complete without them
      std::cerr << "ftstune: " << e.what() << ": no campaign images\n";
      return static_cast<int>(scripts.size());
    }
  }
  const DrawResult d = draw_figures(figs.string(), list);
  if (!d.have_gnuplot) {
    std::cerr << "ftstune: gnuplot not found: wrote " << figs.string() << "/*.gp and figures/data/, but no images\n";
    return 0;
  }
  std::cout << "  drew " << list.size() - d.failed.size() << " of " << list.size() << " figures in " << figs.string()
            << " (PNG and SVG)\n";
  for (const std::string& f : d.failed)
    std::cerr << "ftstune: gnuplot failed on " << (figs / (f + ".gp")).string() << " (see " << f << ".log there)\n";
  return static_cast<int>(d.failed.size());
}

}  // namespace ftstune
