#pragma once
// The interface between the branch-and-bound driver and a problem: enclosures of the
// condition g (certify means sup g < 0 on the box) and of the Lyapunov function V
// (exclude means sup V <= v_min on the box) over a box, and plain-double evaluations at
// points (for counterexamples).

#include <vector>

#include "certify/interval.hpp"

namespace ftstune {
namespace certify {

/// What an evaluator knows about a box.
struct BoxEnclosure {
  /// False when the evaluation met an undecided comparison or a domain event: then g and V
  /// carry no information (the driver splits the box or leaves it undecided).
  bool valid = false;
  Interval g = Interval::entire();  // ⊇ {g(x) : x in the box}
  Interval V = Interval::entire();  // ⊇ {V(x) : x in the box} (entire when there is no V)
  /// Per coordinate, how much it contributes to the width of g's enclosure
  /// (sup|∂g/∂x_j| · width_j; +inf where the derivative enclosure is unbounded). Empty when
  /// unknown: the driver then bisects the relatively widest coordinate.
  std::vector<double> split_score;
  /// Midpoints of the derivative enclosures of g (0 where unbounded), to aim the search for
  /// a counterexample at the corner where the linearisation of g is largest. May be empty.
  std::vector<double> gradient;
  long undecided = 0;  // undecided comparisons seen (flags of the evaluation)
  long domain = 0;     // domain events seen
  /// Two enclosures of the same quantity were disjoint: a soundness bug somewhere. The box
  /// is treated as invalid and the driver counts it (it must stay 0).
  bool inconsistent = false;
};

/// A plain-double evaluation at a point.
struct PointValue {
  double g = 0;
  double V = 0;
};

class BoxEvaluator {
 public:
  virtual ~BoxEvaluator() = default;
  virtual int dimension() const = 0;
  /// Whether V is available (for the excluded set).
  virtual bool has_V() const = 0;
  /// Enclosures over the box [lo, hi] (arrays of dimension()).
  virtual BoxEnclosure enclose(const double* lo, const double* hi) const = 0;
  /// Tight enclosures at the exact point x (used to confirm counterexamples).
  virtual BoxEnclosure enclose_point(const double* x) const { return enclose(x, x); }
  /// g and V at x in plain double arithmetic (what a user replays).
  virtual PointValue evaluate_double(const double* x) const = 0;
};

}  // namespace certify
}  // namespace ftstune
