#pragma once
// Small problems with known answers, for tests of the branch and bound.
//
// ScalarFtsMap: the 1-D FTS-like map x⁺ = x − h·sign(x)|x|^a (0 < a < 1) with V = x².
//   ΔV = (x⁺)² − x² = h|x|^{2a}(h − 2|x|^{1−a}): decrease (ΔV < 0) fails exactly on
//   |x| <= x* = (h/2)^{1/(1−a)} (where |x|^{a−1} h >= 2, and at x = 0 where ΔV = 0).
//   The sign is an explicit branch (undecided on a box that straddles 0).
// BranchStep: g(x) = (x < c) ? left(x) : right(x), to test that an uncertain comparison
//   splits the box or leaves it undecided instead of taking a branch.

#include <cmath>

#include "certify/centred_form.hpp"

namespace ftstune {
namespace certify {

struct ScalarFtsMap {
  static constexpr int kDim = 1;
  double h = 0.1, a = 0.5;

  PieceLayout layout() const {
    PieceLayout L;
    L.g_pieces = 1;
    L.v_pieces = 1;
    return L;
  }
  /// The analytic boundary x* of the set where decrease fails.
  double threshold() const { return std::pow(h / 2, 1 / (1 - a)); }

  template <class T>
  void operator()(const T* x, T* g, T* V) const {
    using std::pow;
    const T X = x[0];
    T next;
    if (X < T(0)) {
      next = X + T(h) * pow(T(-X), a);  // sign(x) = −1
    } else {
      next = X - T(h) * pow(X, a);      // sign(x) = +1 (and 0 at x = 0)
    }
    g[0] = next * next - X * X;
    V[0] = X * X;
  }
};

/// g(x) = (x < c) ? (x − left_root) : (x − right_root), in one variable, no V.
/// With left_root, right_root chosen so that one branch alone would certify a box that the
/// other branch does not, a driver that used the arbitrary result of an undecided
/// comparison would certify wrongly.
struct BranchStep {
  static constexpr int kDim = 1;
  double c = 0.5, left_root = 0.25, right_root = 0.75;
  bool less_than = true;  // use (x < c); false: use !(x >= c), the other default outcome

  PieceLayout layout() const {
    PieceLayout L;
    L.g_pieces = 1;
    return L;
  }
  template <class T>
  void operator()(const T* x, T* g, T*) const {
    const T X = x[0];
    const bool left = less_than ? (X < T(c)) : !(X >= T(c));
    g[0] = left ? T(X - T(left_root)) : T(X - T(right_root));
  }
};

}  // namespace certify
}  // namespace ftstune
