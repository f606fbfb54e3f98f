#pragma once
// certify: a problem's [certify] section run through the interval branch and bound, the
// seeded sampling of its certified boxes, the problem a counterexample starts from, and the
// independent re-check of a certificate (MPFI at a higher precision).
//
// What is certified (docs/certify.md): for every point of a certified box, the condition
// holds for the exact real-arithmetic one-step map of the law and plant with the problem's
// parameters as the exact binary numbers the file gives (p, J, gains, Δt). A rollout in double
// computes the same map with rounding; the sampling below measures that difference.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "certify/box_evaluator.hpp"
#include "certify/branch_and_bound.hpp"
#include "certify/certify_spec.hpp"
#include "src/problem.hpp"

namespace ftstune {
namespace certify {

/// Seeded points in certified boxes (a leaf chosen in proportion to its volume, the point
/// uniform in it) evaluated in double through the core's code path.
struct SampleCheck {
  long points = 0;
  long violations = 0;        // g > 64 ε (|V_k| + |V_k + g|): beyond rounding
  double max_g = -1e300;      // largest g seen
  double max_g_over_V = -1e300;
};

struct CertifyResult {
  CertifySpec spec;
  std::vector<ResolvedCoordinate> coordinates;  // every coordinate of the function, in order
  bool tracking = false;                        // attitude with Ω_d coordinates (12)
  std::string function_text, condition_text;    // for people: "V_att (66) over one attitude step, hover"
  std::vector<std::pair<std::string, double>> parameters;  // gains, J, Δt, ... the map depends on
  CertifySummary summary;                       // over every coordinate (fixed ones of width 0)
  SampleCheck samples;
};

/// The evaluator of (pb, spec). Throws ProblemError when they do not make a map.
std::unique_ptr<BoxEvaluator> make_evaluator(const Problem& pb, const CertifySpec& spec);
/// Whether (pb, spec) is the 12-coordinate attitude tracking map.
bool is_tracking(const CertifySpec& spec);

/// What a certification of (pb, spec) is about, before any box is evaluated: the spec, the
/// coordinates, function_text, condition_text and parameters (the summary and samples
/// empty). Throws ProblemError when (pb, spec) do not make a map. The checker compares a
/// certificate's claims with these.
CertifyResult describe_certification(const Problem& pb, const CertifySpec& spec);

/// Runs the branch and bound and the sampling. `threads` >= 1; `progress` as in CertifyOptions.
/// Throws ProblemError on a spec that does not make a map, Interrupted on a signal.
CertifyResult certify_problem(const Problem& pb, const CertifySpec& spec, int threads,
                              std::function<void(long, long, double)> progress = {});
/// The same on `executor`'s threads or MPI ranks (collective under MPI: every rank gets the
/// same result; the sampling runs on each). Also throws exec::RankLost.
CertifyResult certify_problem(const Problem& pb, const CertifySpec& spec, exec::Executor& executor,
                              std::function<void(long, long, double)> progress = {});

SampleCheck sample_certified(const BoxEvaluator& ev, const CertifySummary& s, long n, std::uint64_t seed);

/// The problem `simulate` starts from to show a counterexample: its step 0 is the certified
/// map at `point` (every coordinate): hover on b_d = 0 with R_d = I, the fully actuated loop,
/// no disturbance or noise, 10 steps. nullopt when there is none (tracking: Ω_d,k, Ω_d,k+1
/// cannot be set in a scenario).
std::optional<Problem> counterexample_problem(const Problem& pb, const CertifySpec& spec, const std::vector<double>& point);

// ---- the independent check ----------------------------------------------------------------

/// A certificate as read back from its JSON (over the region's coordinates only).
struct Certificate {
  std::vector<std::string> coordinates;
  std::vector<double> lower, upper;  // the region
  std::vector<int> tree;             // CertifySummary::tree, indices into `coordinates`
  struct Box {
    std::vector<double> lower, upper;
    Verdict verdict = Verdict::undecided;
    long depth = 0;  // its depth in the tree, as claimed
    bool violated_everywhere = false;  // refuted boxes: the condition fails at every point, as claimed
  };
  std::vector<Box> boxes;
  struct Point {
    std::vector<double> point;
    double dV = 0, V = 0;               // in double, as claimed
    double enclosure_lo = 0, enclosure_hi = 0;  // dV_enclosure, as claimed
    long leaf = -1;  // index of its box in `boxes`
  };
  std::vector<Point> counterexamples;
  double v_min = 0;
  // the claims derived from the leaves, as the certificate states them
  VolumeFractions fractions;
  double certified_of_judged = 0;
  std::string status;  // "complete" or "limits_reached"
  bool hit_depth = false, hit_boxes = false, hit_time = false;
  long max_depth_reached = 0;
  SampleCheck samples;  // points, violations, max_g (max_dV), max_g_over_V
};

/// The certificate a run states (what certify --json writes, as the checker reads it back).
Certificate certificate_of(const CertifyResult& R);

struct CheckOptions {
  long bits = 128;          // MPFI precision
  int threads = 1;
  /// Evaluations per box before it counts as not re-certified; 0: by the dimension n of the
  /// certificate, sub_box_budget(n). The natural extension the check uses needs about 2^n
  /// times more sub-boxes than the run's centred form to reach the same width in n
  /// coordinates at once.
  long max_sub_boxes = 0;
};

/// The default budget of sub-boxes per box: 64 up to 6 coordinates, doubled per coordinate
/// beyond (12 coordinates: 4096; at most 2^20).
long sub_box_budget(int dimension);

struct CheckResult {
  bool ok = false;
  long certified = 0, certified_split = 0;  // certified boxes re-checked; those that needed sub-boxes
  long excluded = 0, counterexamples = 0, evaluations = 0;
  long failures = 0;
  std::vector<std::string> messages;  // the first failures, for people
  double seconds = 0;
};

/// Re-checks `c` against (pb, spec) independently of the run that made it: the leaves must
/// tile the spec's region by the bisection tree (exactly, each at its claimed depth), the
/// fractions, certified_of_judged, status and max_depth_reached must be the leaves', every
/// certified box must have sup g < 0 and every excluded box sup V <= v_min in MPFI at `bits`
/// (natural extension, bisected up to max_sub_boxes evaluations), every refuted box must hold
/// exactly one counterexample, which must replay in double to its claimed dV and V (g >= 0,
/// V > v_min) and be proved in MPFI at the point (inf g >= 0, meeting its claimed enclosure),
/// and the seeded sampling of the certified boxes must replay to the claimed figures. Each
/// failure message names the field.
CheckResult check_certificate(const Problem& pb, const CertifySpec& spec, const Certificate& c, const CheckOptions& opt);

}  // namespace certify
}  // namespace ftstune
