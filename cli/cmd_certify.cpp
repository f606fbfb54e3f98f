// ftstune certify: prove one-step Lyapunov decrease over a box of states ([certify]) by
// interval branch and bound; --check re-checks a certificate independently (MPFI).
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "certify/certify.hpp"
#include "campaign/progress.hpp"
#include "cli/certificate_file.hpp"
#include "cli/command.hpp"
#include "cli/figures.hpp"
#include "cli/format.hpp"
#include "cli/output.hpp"
#include "cli/outputs.hpp"
#include "cli/parallel.hpp"
#include "cli/results.hpp"
#include "ftstune_version.hpp"
#include "src/problem_io.hpp"
#include "src/thread_pool.hpp"

namespace ftstune {
namespace {

using certify::CertifyResult;
using certify::Verdict;

struct CertifyArgs {
  ProblemArgs problem;
  std::string json, out, check;
  int threads = 0;
  ParallelOptions parallel;  // its threads: `threads`
  long bits = 128;
  bool progress = false, no_progress = false;
  long max_sub_boxes = 0;  // 0: certify::sub_box_budget(the certificate's dimension)
};

std::string g17(double x) {
  std::ostringstream s;
  s.precision(17);
  s << x;
  return s.str();
}

/// 2-D slices of the leaves through the origin of the other coordinates: (r_x, omega_x) and
/// (r_x, r_y) for attitude, (b_err_x, v_err_x) and (b_err_x, b_err_y) for position. CSV rows
/// x_lo, x_hi, y_lo, y_hi, verdict index.
std::string slice_csv(const certify::CertifySummary& s, int a, int b) {
  std::ostringstream os;
  os.precision(17);
  os << "x_lo,x_hi,y_lo,y_hi,verdict\n";
  const int n = static_cast<int>(s.lower.size());
  for (const certify::Leaf& l : s.leaves) {
    bool meets = true;
    for (int j = 0; j < n && meets; ++j) {
      if (j == a || j == b) continue;
      const double c = std::min(std::max(0.0, s.lower[j]), s.upper[j]);
      meets = l.lower[j] <= c && c <= l.upper[j];
    }
    if (meets)
      os << l.lower[a] << "," << l.upper[a] << "," << l.lower[b] << "," << l.upper[b] << ","
         << static_cast<int>(l.verdict) << "\n";
  }
  return os.str();
}

/// A certify coordinate with its unit, for an axis label: "r_x (rad)", "omega_x (rad/s)", ...
std::string axis_label(const std::string& name) {
  auto starts = [&](const char* p) { return name.rfind(p, 0) == 0; };
  const char* unit = starts("r_") ? "rad" : starts("omega") || starts("Omegad") ? "rad/s" : starts("b_err") ? "m"
                   : starts("v_err") ? "m/s" : "";
  return *unit ? name + " (" + unit + ")" : name;
}

std::string slice_body(const std::string& data, const std::string& xl, const std::string& yl, const std::string& title) {
  const std::string f = "'../data/" + data + "'";
  std::string body = "  set title '" + title + "' noenhanced\n  set xlabel '" + xl + "' noenhanced\n  set ylabel '" + yl +
                     "' noenhanced\n  set style fill solid 0.8 border lc rgb '#444444'\n  unset grid\n";
  const char* names[4] = {"certified", "refuted", "excluded", "undecided"};
  const char* colours[4] = {"#4daf4a", "#e41a1c", "#999999", "#ffd92f"};
  body += "  plot ";
  for (int v = 0; v < 4; ++v) {
    if (v) body += ", \\\n       ";
    body += f + " every ::1 using ($5 == " + std::to_string(v) +
            " ? ($1+$2)/2 : NaN):(($3+$4)/2):(($2-$1)/2):(($4-$3)/2) with boxxyerror lc rgb '" + colours[v] + "' title '" +
            names[v] + "'";
  }
  return body + "\n";
}

int run_check(const CertifyArgs& a) {
  // the file, then every field's shape (exit 2), then the claims and the proof (exit 1)
  const nlohmann::json j = load_certificate_json(a.check);
  const certify::Certificate c = read_certificate(j, a.check);
  ProblemFile pf;
  if (!a.problem.problem.empty()) {
    pf = load_problem_file(a.problem);
  } else {
    if (!j.contains("problem_toml") || !j["problem_toml"].is_string())
      throw ProblemError(shorten(a.check) + ": has no problem_toml (give the PROBLEM it was made from)");
    pf = read_problem_file(ProblemDocument::parse(j["problem_toml"].get<std::string>(), shorten(a.check) + " (problem_toml)"));
  }
  if (!pf.certify) throw UsageError(shorten(pf.problem.source) + ": no [certify] section");
  const std::vector<std::string> claims = claim_mismatches(j, pf, a.check);
  certify::CheckOptions o;
  o.bits = a.bits;
  o.threads = thread_count(a.threads);
  o.max_sub_boxes = a.max_sub_boxes > 0 ? a.max_sub_boxes : certify::sub_box_budget(static_cast<int>(c.coordinates.size()));
  const certify::CheckResult r = certify::check_certificate(pf.problem, *pf.certify, c, o);
  std::cout << "ftstune " FTSTUNE_VERSION " certify --check " << shorten(a.check) << " (MPFI at " << o.bits
            << " bits, natural extension, at most " << o.max_sub_boxes << " sub-boxes per box, " << o.threads
            << " threads)\n"
            << "  claims against the problem: " << (claims.empty() ? "all agree" : std::to_string(claims.size()) + " differ")
            << " (function, condition, region, fixed values, parameters, limits, the problem record)\n"
            << "  tiling, fractions, status and samples re-derived; " << r.certified << " certified boxes re-proved ("
            << r.certified_split << " needed sub-boxes), " << r.excluded << " excluded boxes, " << r.counterexamples
            << " counterexamples replayed; " << r.evaluations << " MPFI evaluations in " << fixed(r.seconds, 1) << " s\n"
            << "  not re-proved (statistics of the run that made it): seconds, boxes_per_second, threads, "
               "invalid_evaluations, versions; boxes_evaluated, limits.hit_time and inconsistent_enclosures only as the "
               "message states them; a counterexample's dV_enclosure is checked to be a true enclosure, not re-derived\n";
  for (const std::string& m : claims) std::cout << "  FAILED: " << m << "\n";
  for (const std::string& m : r.messages) std::cout << "  FAILED: " << m << "\n";
  const long failures = r.failures + static_cast<long>(claims.size());
  std::cout << (failures == 0 ? "certificate holds\n"
                              : "certificate does NOT hold (" + std::to_string(failures) + " failures)\n");
  return failures == 0 ? 0 : 1;
}

/// The summary a certification prints.
void print_certify(const ProblemFile& pf, const CertifyResult& R, const exec::Executor& ex, int threads) {
  const certify::CertifySummary& S = R.summary;
  std::cout << "ftstune " FTSTUNE_VERSION " certify " << pf.problem.source << "\n  function  " << R.function_text
            << "\n  condition " << R.condition_text << "\n  region   ";
  for (size_t i = 0; i < S.names.size(); ++i)
    std::cout << " " << S.names[i] << " [" << gen(S.lower[i]) << ", " << gen(S.upper[i]) << "]";
  std::cout << "\n  status " << to_string(S.status) << ": " << S.message << "\n"
            << "  volume fractions: certified " << fixed(100 * S.fractions.certified, 4) << " %, refuted "
            << fixed(100 * S.fractions.refuted, 4) << " % (violated everywhere "
            << fixed(100 * S.fractions.violated_everywhere, 4) << " %), excluded " << sci(100 * S.fractions.excluded, 3)
            << " %, undecided " << sci(100 * S.fractions.undecided, 3)
            << " % (of the region's volume)\n  decided: certified + violated everywhere "
            << fixed(100 * (S.fractions.certified + S.fractions.violated_everywhere), 4)
            << " %\n  certified " << fixed(100 * S.certified_of_judged, 4)
            << " % of the non-excluded volume; " << S.counterexamples.size() << " counterexamples\n"
            << "  " << S.boxes_evaluated << " boxes in " << fixed(S.seconds, 1) << " s (" << fixed(S.boxes_per_second, 0)
            << " boxes/s, " << (mpi_active() ? ex.describe() : std::to_string(threads) + " threads")
            << "), max depth " << S.max_depth_reached << ", invalid evaluations "
            << S.invalid_evaluations << ", inconsistent enclosures " << S.inconsistent_enclosures << "\n"
            << "  " << R.samples.points << " seeded points in certified boxes (seed " << R.spec.seed << "): "
            << R.samples.violations << " violate the condition in double beyond rounding; largest dV "
            << (R.samples.points ? sci(R.samples.max_g, 3) : std::string("-")) << "\n";
  if (!S.counterexamples.empty()) {
    double worst = -1e300;
    for (const auto& c : S.counterexamples) worst = std::max(worst, c.g_double);
    std::cout << "  largest counterexample dV " << sci(worst, 3) << " (each replays in double and is proved by the "
              << "interval evaluation at the point)\n";
  }
}

/// The largest counterexamples as problems `simulate` starts from: DIR/counterexamples/.
void write_counterexamples(const std::string& dir, const ProblemFile& pf, const CertifyResult& R, Outputs& out) {
  const certify::CertifySummary& S = R.summary;
  std::vector<size_t> order(S.counterexamples.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&S](size_t x, size_t y) {
    return S.counterexamples[x].g_double > S.counterexamples[y].g_double;
  });
  const size_t nfiles = std::min<size_t>(order.size(), static_cast<size_t>(R.spec.counterexample_files));
  for (size_t k = 0; k < nfiles; ++k) {
    const certify::Counterexample& c = S.counterexamples[order[k]];
    const auto pb = certify::counterexample_problem(pf.problem, R.spec, c.point);
    if (!pb) break;
    std::string pt;
    for (size_t i = 0; i < c.point.size(); ++i) pt += (i ? ", " : "") + S.names[i] + " = " + g17(c.point[i]);
    char name[64];
    std::snprintf(name, sizeof name, "/counterexamples/ce-%03zu.toml", k);
    out.put(dir + name,
            problem_to_toml(*pb, {"Counterexample " + std::to_string(order[k]) + " of ftstune " FTSTUNE_VERSION
                                  " certify " + pf.problem.source,
                                  pt, "dV = " + g17(c.g_double) + " at V = " + g17(c.V_double) +
                                          " (step 0 of this problem is the certified map at that point)",
                                  "replay: ftstune simulate THIS_FILE --out DIR"}));
  }
}

/// Two slices of the leaves through 0 of the other coordinates: DIR/data/*.csv and their
/// figures, drawn when gnuplot is there.
void write_slices(const std::string& dir, const CertifyResult& R, Outputs& out) {
  const certify::CertifySummary& S = R.summary;
  const bool att = R.spec.function == certify::Function::attitude;
  const std::vector<std::pair<int, int>> pairs = {{0, 3}, {0, 1}};
  std::vector<Figure> figs;
  for (const auto& [x, y] : pairs) {
    const std::string nm = "slice_" + S.names[x] + "_" + S.names[y];
    out.put(dir + "/data/" + nm + ".csv", slice_csv(S, x, y));
    out.put(dir + "/figures/" + nm + ".gp",
            gnuplot_script(nm, slice_body(nm + ".csv", axis_label(S.names[x]), axis_label(S.names[y]),
                                          "leaves meeting the slice through 0 of the other coordinates (" +
                                              std::string(att ? "V_att" : "translational V") + ")"),
                           900, 800));
    figs.push_back({nm, "leaves in the (" + S.names[x] + ", " + S.names[y] + ") slice"});
  }
  const DrawResult d = draw_figures(dir + "/figures", figs);
  for (const Figure& f : figs)
    if (d.have_gnuplot && std::find(d.failed.begin(), d.failed.end(), f.name) == d.failed.end()) {
      out.wrote(dir + "/figures/" + f.name + ".png");
      out.wrote(dir + "/figures/" + f.name + ".svg");
    }
  if (!d.have_gnuplot) std::cout << "  gnuplot not found: figures/*.gp written, not drawn\n";
}

int run(const CertifyArgs& a) {
  if (!a.check.empty()) return run_check(a);
  if (a.problem.problem.empty()) throw UsageError("certify: PROBLEM is required (unless --check FILE)");
  Outputs out("certify");
  const ProblemFile pf = load_problem_file(a.problem);
  if (!pf.certify) throw UsageError(pf.problem.source + ": no [certify] section (see problems/hover-attitude-certify.toml)");
  // threads, or MPI ranks under mpirun: every process computes, the writer (rank 0) prints and writes
  ParallelOptions po = a.parallel;
  po.threads = a.threads;
  const std::unique_ptr<exec::Executor> ex = make_executor(po);
  collective_check(*ex, [&] {
    out.file(a.json);
    out.directory(a.out);
  });
  if (mpi_active() && ex->is_writer()) std::cerr << "ftstune certify: " << ex->describe() << "\n";
  const int threads = ex->workers();  // every compute thread of every process
  // a progress line on stderr (a terminal, or --progress): the search has no known total, so it
  // shows the boxes, the frontier still to evaluate and the time against max_seconds
  const bool draw = ex->is_writer() && !a.no_progress && (a.progress || campaign::stderr_is_terminal());
  std::function<void(long, long, double)> progress;
  if (draw)
    progress = [max_s = pf.certify->max_seconds, last = -1.0](long boxes, long frontier, double s) mutable {
      if (frontier > 0 && last >= 0 && s - last < 0.2) return;  // at most 5 redraws per second, and the last
      last = s;
      std::fprintf(stderr, "\r  certify: %ld boxes (%.0f/s), frontier %ld, %.0f s of at most %.0f s   ", boxes,
                   s > 0 ? boxes / s : 0.0, frontier, s, max_s);
      std::fflush(stderr);
    };
  const CertifyResult R = run_certify(pf, *ex, progress);
  if (draw) std::fprintf(stderr, "\n");
  if (!ex->is_writer()) return 0;
  const certify::CertifySummary& S = R.summary;
  print_certify(pf, R, *ex, threads);
  const nlohmann::json cert = certificate_json(pf, R, threads);
  if (!a.json.empty()) out.stage(a.json, json_text(cert, pf.problem, pf.tune ? &*pf.tune : nullptr));
  if (!a.out.empty()) {
    out.put(a.out + "/certificate.json", json_text(cert, pf.problem, pf.tune ? &*pf.tune : nullptr));
    write_counterexamples(a.out, pf, R, out);
    write_slices(a.out, R, out);
  }
  const bool trouble = S.inconsistent_enclosures > 0 || R.samples.violations > 0;
  out.commit(trouble ? "numerical trouble" : to_string(S.status));
  if (!a.json.empty()) std::cout << "wrote " << a.json << "\n";
  if (!a.out.empty()) std::cout << "wrote " << a.out << "\n";
  if (trouble) {
    std::cout << "NUMERICAL TROUBLE: " << (S.inconsistent_enclosures ? "inconsistent interval enclosures; " : "")
              << (R.samples.violations ? "sampled points of certified boxes violate the condition" : "") << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

void add_certify(CLI::App& app, Commands& c) {
  auto a = std::make_shared<CertifyArgs>();
  auto* cmd = app.add_subcommand("certify", "prove one-step Lyapunov decrease over a box of states ([certify]) by "
                                            "interval branch and bound; --check re-checks a certificate");
  add_problem_options(cmd, a->problem, true);
  cmd->add_option("--json", a->json, "write the certificate (every leaf, counterexamples, fractions) as JSON");
  cmd->add_option("--out", a->out, "write certificate.json, counterexample problem files and 2-D slice figures");
  add_parallel_options(cmd, a->parallel, &a->threads);
  cmd->add_flag("--progress", a->progress, "draw the progress line on stderr even when it is not a terminal");
  cmd->add_flag("--no-progress", a->no_progress, "never draw the progress line");
  cmd->add_option("--check", a->check, "re-check this certificate independently (MPFI) and fail if any box does not hold");
  cmd->add_option("--bits", a->bits, "--check: MPFI precision in bits")->check(integer_in(64, 4096));
  cmd->add_option("--max-sub-boxes", a->max_sub_boxes,
                  "--check: MPFI evaluations per box at most (default: 64, doubled per coordinate beyond 6)")
      ->check(integer_in(1, 1000000));
  c.add(cmd, [a] { return run(*a); });
}

}  // namespace ftstune
