#pragma once
// Interval branch and bound: partitions a box of named coordinates into leaves, each with
// a verdict about the condition g(x) < 0 (g from a BoxEvaluator):
//   certified   sup g < 0 on the whole leaf (rigorous: from interval enclosures);
//   refuted     the leaf contains a point x with g(x) >= 0 in plain double AND in an interval
//               evaluation at the exact point (inf g >= 0), and V(x) > v_min;
//   excluded    sup V <= v_min on the whole leaf (not judged: the excluded set);
//   undecided   none of the above when a limit stopped the bisection (depth, boxes, time).
//
// Algorithm: rounds over the frontier of the bisection tree (breadth first). Every box of a
// round is evaluated independently, one task of exec::map_tasks on the shared executor
// (threads, or MPI ranks: the outcome is a function of the box alone and travels bit for
// bit, so every process holds the same outcomes), then, on every process, in frontier order,
// it becomes a leaf or is bisected into (left, right). The leaves are returned in pre-order
// of the tree, so the result does not depend on the number of threads or ranks. The time
// limit is the only input that makes it depend on timing: boxes not evaluated when the time
// is up are left undecided (CertifySummary::hit_time tells); each box's task decides that
// from its own process's clock (seconds since that process entered certify_region).
//
// Bisection rule: the coordinate with the largest split score sup|∂g/∂x_j|·width_j from the
// evaluator's derivative enclosures; coordinates with an unbounded derivative enclosure come
// first (among them the relatively widest), unless they are already 64 times narrower
// (relative to the root box) than the relatively widest coordinate; without scores (invalid
// evaluation) the relatively widest coordinate (width / root width). Ties: lowest index.
//
// An evaluation with an undecided branch or a domain event is invalid: its box is bisected
// (by the relative-width rule) while the depth allows, and otherwise left undecided. A
// branch is therefore never decided by whatever an uncertain comparison returned.

#include <functional>
#include <string>
#include <vector>

#include "certify/box_evaluator.hpp"

namespace ftstune::exec {
class Executor;
}

namespace ftstune {
namespace certify {

enum class Verdict { certified, refuted, excluded, undecided };
const char* to_string(Verdict v);

struct CertifyLimits {
  int max_depth = 60;           // bisections from the root, at most 120
  long max_boxes = 10000000;    // box evaluations
  double max_seconds = 600;     // wall time
  /// Refuted boxes at depth < refine_refuted_depth are bisected further (to sharpen the
  /// boundary of the violating set), unless the enclosure shows g >= 0 on the whole box
  /// (then it is a refuted leaf "violated everywhere"); at or below that depth a refuted
  /// box is a leaf.
  int refine_refuted_depth = 0;
};

struct CertifyOptions {
  std::vector<std::string> names;     // coordinate names, in order
  std::vector<double> lower, upper;   // the region
  bool use_v_min = false;             // exclude boxes with sup V <= v_min
  double v_min = 0;
  CertifyLimits limits;
  int threads = 1;  // without `executor`: a ThreadExecutor of this many threads
  /// Where the boxes are evaluated (threads or MPI ranks; collective under MPI: every rank
  /// calls certify_region with the same options and gets the same summary). May be null.
  exec::Executor* executor = nullptr;
  /// Called on the calling thread (the writer's, under MPI) after every round (boxes evaluated so far, frontier size,
  /// seconds); for progress output by the caller. May be empty.
  std::function<void(long, long, double)> progress;
};

struct Counterexample {
  std::vector<double> point;
  double g_double = 0, V_double = 0;  // plain double evaluation
  Interval g, V;                      // interval evaluation at the exact point (g.lo() >= 0)
  int leaf = -1;                      // index of its leaf in CertifySummary::leaves
};

struct Leaf {
  std::vector<double> lower, upper;
  Verdict verdict = Verdict::undecided;
  int depth = 0;
  bool evaluated = false;  // false: limits stopped before evaluating it, or it inherited a
                           // counterexample from its parent
  bool valid = false;      // the last evaluation decided every branch
  Interval g = Interval::entire(), V = Interval::entire();  // its enclosures
  int counterexample = -1;  // index into CertifySummary::counterexamples
  /// Refuted leaves only: inf g >= 0 (and inf V > v_min) on the whole leaf, i.e. the
  /// condition fails at every point of it (a rigorous statement, like certified).
  bool violated_everywhere = false;
};

enum class CertifyStatus { complete, limits_reached, bad_input };
const char* to_string(CertifyStatus s);

struct VolumeFractions {
  double certified = 0, refuted = 0, excluded = 0, undecided = 0;  // of the region's volume
  double violated_everywhere = 0;  // the part of `refuted` in leaves violated everywhere
};

struct CertifySummary {
  CertifyStatus status = CertifyStatus::bad_input;
  std::string message;
  std::vector<std::string> names;
  std::vector<double> lower, upper;
  std::vector<Leaf> leaves;                     // pre-order of the bisection tree
  /// The bisection tree in pre-order: -1 for a leaf (the next one of `leaves`), otherwise the
  /// coordinate the node was bisected in (at Interval(lo, hi).mid(); left child first). From
  /// the region and this list the leaves' boxes follow exactly (certificate_tiles checks it).
  std::vector<int> tree;
  std::vector<Counterexample> counterexamples;  // in leaf order
  VolumeFractions fractions;
  double certified_of_judged = 0;  // certified volume / (volume − excluded volume)
  long boxes_evaluated = 0;        // calls of enclose()
  long invalid_evaluations = 0;    // evaluations with an undecided branch / domain event
  long inconsistent_enclosures = 0;  // must be 0 (disjoint enclosures of one quantity)
  int max_depth_reached = 0;
  bool hit_depth = false, hit_boxes = false, hit_time = false;
  double seconds = 0;
  double boxes_per_second = 0;
};

/// Runs the branch and bound. Throws nothing on bad input: status bad_input + message.
CertifySummary certify_region(const BoxEvaluator& evaluator, const CertifyOptions& options);

}  // namespace certify
}  // namespace ftstune
