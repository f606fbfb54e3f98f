#pragma once
// MeanValueEvaluator: encloses a function given as a templated functor over a box, by the
// natural interval extension intersected with a (partially) centred mean-value form.
//
// The functor F computes g (and V) as sums of terms; each term may be computed by several
// algebraically equal alternatives ("pieces"), whose enclosures are intersected:
//
//   struct F {
//     static constexpr int kDim = n;
//     PieceLayout layout() const;                       // pieces and the term of each
//     template <class T> void operator()(const T* x, T* g_pieces, T* V_pieces) const;
//     void replay(const double* x, double& g, double& V) const;  // plain double (optional
//                                                       // semantics: what a user replays)
//   };
//
// Per piece p with natural enclosure p(X) and derivative enclosures D_j ⊇ {∂p/∂x_j (x) :
// x ∈ X} from one evaluation on ceres::Jet<Interval, n>, let S = {j : D_j bounded}. The
// mean-value theorem applied in the coordinates S, for each fixed value of the others,
// gives
//   p(X) ⊆ p(X_S := m_S) + Σ_{j∈S} D_j (X_j − m_j)
// with m the midpoint and the first term evaluated on the box whose S-coordinates are the
// points m_j (one Interval evaluation per distinct S). Validity: the Jet evaluation decided
// every branch for the whole box (otherwise the evaluation is discarded), so p is one
// composition of elementary functions on X, and its derivative enclosures contain the
// (Clarke generalised) partial derivatives; where a function has an unbounded derivative
// (x^q at 0, z_K at s_K = 0) the enclosure is unbounded and that coordinate is not centred.
// Each piece's enclosure is p(X) ∩ centred; a term's is the intersection over its pieces
// (each encloses the same real function); g and V are the sums of their terms.
// Order: the natural extension on Interval first; only when it does not certify the box
// (sup g >= 0) the Jet evaluation and the centred forms (which also give the split score).

#include <algorithm>
#include <array>
#include <cmath>
#include <type_traits>

#include "certify/box_evaluator.hpp"
#include "certify/interval_core.hpp"

namespace ftstune {
namespace certify {

inline constexpr int kMaxPieces = 8;

struct PieceLayout {
  int g_pieces = 0;
  int g_term[kMaxPieces] = {};
  int v_pieces = 0;
  int v_term[kMaxPieces] = {};
};

namespace detail {
template <class F, class = void>
struct has_replay : std::false_type {};
template <class F>
struct has_replay<F, std::void_t<decltype(std::declval<const F&>().replay(
                         std::declval<const double*>(), std::declval<double&>(),
                         std::declval<double&>()))>> : std::true_type {};
}  // namespace detail

template <class F>
class MeanValueEvaluator : public BoxEvaluator {
 public:
  static constexpr int N = F::kDim;
  using Jet = IJet<N>;

  /// centred: use the mean-value forms (otherwise the natural extension only);
  /// natural_first: return the natural extension at once when it certifies the box.
  explicit MeanValueEvaluator(F f, bool centred = true, bool natural_first = true)
      : f_(std::move(f)), centred_(centred), natural_first_(natural_first) {
    layout_ = f_.layout();
  }
  const F& function() const { return f_; }

  int dimension() const override { return N; }
  bool has_V() const override { return layout_.v_pieces > 0; }

  BoxEnclosure enclose(const double* lo, const double* hi) const override {
    BoxEnclosure out;
    const int P = layout_.g_pieces, Q = layout_.v_pieces;
    // The natural interval extension first (cheap): when it already certifies (sup g < 0)
    // the derivatives are not needed (the box is a leaf; no split score).
    if (natural(lo, hi, out)) return out;
    const Interval natural_g = out.g, natural_V = out.V;
    Jet g[kMaxPieces], V[kMaxPieces];
    {
      FlagScope scope;
      std::array<Jet, N> x;
      for (int j = 0; j < N; ++j) x[j] = Jet(Interval(lo[j], hi[j]), j);
      f_(x.data(), g, V);
      out.undecided = scope.flags().undecided;
      out.domain = scope.flags().domain;
      if (!scope.clean()) return out;  // invalid: a branch or domain was undecided
    }
    Interval X[N];
    for (int j = 0; j < N; ++j) X[j] = Interval(lo[j], hi[j]);
    Interval enc_g[kMaxPieces], enc_V[kMaxPieces];
    centred_pieces(X, g, V, enc_g, enc_V, out);
    // Terms: intersection over alternatives; g, V: sums of terms (and ∩ the natural sums,
    // which were computed from the same pieces' Interval evaluation).
    out.g = meet(sum_terms(enc_g, layout_.g_term, P, out), natural_g, out);
    out.V = Q > 0 ? meet(sum_terms(enc_V, layout_.v_term, Q, out), natural_V, out) : Interval::entire();
    if (out.inconsistent) return out;
    split_scores(X, g, out);
    out.valid = true;
    return out;
  }

 private:
  /// The natural extension over the box into out.g, out.V; true when that settles the box
  /// (invalid, inconsistent, certified with natural_first, or no centred form wanted).
  bool natural(const double* lo, const double* hi, BoxEnclosure& out) const {
    Interval xi[N], gi[kMaxPieces], Vi[kMaxPieces];
    for (int j = 0; j < N; ++j) xi[j] = Interval(lo[j], hi[j]);
    FlagScope scope;
    f_(xi, gi, Vi);
    out.undecided = scope.flags().undecided;
    out.domain = scope.flags().domain;
    if (!scope.clean()) return true;  // invalid: a branch or domain was undecided
    out.g = sum_terms(gi, layout_.g_term, layout_.g_pieces, out);
    out.V = layout_.v_pieces > 0 ? sum_terms(Vi, layout_.v_term, layout_.v_pieces, out) : Interval::entire();
    if (out.inconsistent) return true;
    if ((natural_first_ && out.g.hi() < 0) || !centred_) {
      out.valid = true;
      return true;
    }
    return false;
  }

  /// Each piece's enclosure: its natural value (the Jet's) ∩ its centred form, one Interval
  /// evaluation per distinct set S of centred coordinates.
  void centred_pieces(const Interval* X, const Jet* g, const Jet* V, Interval* enc_g, Interval* enc_V,
                      BoxEnclosure& out) const {
    const int P = layout_.g_pieces, Q = layout_.v_pieces;
    double m[N];
    Interval dX[N];
    for (int j = 0; j < N; ++j) {
      m[j] = X[j].mid();
      dX[j] = X[j] - Interval(m[j]);
    }
    unsigned mask_g[kMaxPieces], mask_V[kMaxPieces];
    for (int p = 0; p < P; ++p) mask_g[p] = centred_ ? bounded_mask(g[p]) : 0u;
    for (int p = 0; p < Q; ++p) mask_V[p] = centred_ ? bounded_mask(V[p]) : 0u;
    unsigned done[2 * kMaxPieces];
    int ndone = 0;
    for (int k = 0; k < P + Q; ++k) {
      const unsigned mask = k < P ? mask_g[k] : mask_V[k - P];
      if (mask == 0 || std::find(done, done + ndone, mask) != done + ndone) continue;
      done[ndone++] = mask;
      Interval xc[N], gc[kMaxPieces], Vc[kMaxPieces];
      for (int j = 0; j < N; ++j) xc[j] = (mask >> j & 1u) ? Interval(m[j]) : X[j];
      bool ok;
      {
        FlagScope scope;
        f_(xc, gc, Vc);
        ok = scope.clean();
      }
      if (!ok) continue;
      for (int p = 0; p < P; ++p)
        if (mask_g[p] == mask) enc_g[p] = centred_value(gc[p], g[p], dX, mask);
      for (int p = 0; p < Q; ++p)
        if (mask_V[p] == mask) enc_V[p] = centred_value(Vc[p], V[p], dX, mask);
    }
    // natural ∩ centred (when the centred form was computed)
    for (int p = 0; p < P; ++p) enc_g[p] = meet(g[p].a, mask_g[p] ? enc_g[p] : Interval::entire(), out);
    for (int p = 0; p < Q; ++p) enc_V[p] = meet(V[p].a, mask_V[p] ? enc_V[p] : Interval::entire(), out);
  }

  /// Split score and gradient: per term the alternative with the smallest bound.
  void split_scores(const Interval* X, const Jet* g, BoxEnclosure& out) const {
    const int P = layout_.g_pieces;
    out.split_score.assign(N, 0.0);
    out.gradient.assign(N, 0.0);
    for (int t = 0; t < P; ++t) {
      bool any = false;
      for (int p = 0; p < P; ++p) any = any || layout_.g_term[p] == t;
      if (!any) continue;
      for (int j = 0; j < N; ++j) {
        double best = detail::kInf, grad = 0.0;
        for (int p = 0; p < P; ++p) {
          if (layout_.g_term[p] != t) continue;
          const Interval& d = g[p].v[j];
          const double w = X[j].width();
          const double s = d.bounded() ? (w == 0 ? 0.0 : d.mag() * w) : detail::kInf;
          if (s < best) {
            best = s;
            grad = d.bounded() ? d.mid() : 0.0;
          }
        }
        out.split_score[j] += best;
        out.gradient[j] += grad;
      }
    }
  }

 public:
  /// The natural interval extension at a point (no derivatives needed).
  BoxEnclosure enclose_point(const double* x) const override {
    BoxEnclosure out;
    Interval xi[N], g[kMaxPieces], V[kMaxPieces];
    for (int j = 0; j < N; ++j) xi[j] = Interval(x[j]);
    {
      FlagScope scope;
      f_(xi, g, V);
      out.undecided = scope.flags().undecided;
      out.domain = scope.flags().domain;
      if (!scope.clean()) return out;
    }
    out.g = sum_terms(g, layout_.g_term, layout_.g_pieces, out);
    out.V = layout_.v_pieces > 0 ? sum_terms(V, layout_.v_term, layout_.v_pieces, out) : Interval::entire();
    out.valid = !out.inconsistent;
    return out;
  }

  PointValue evaluate_double(const double* x) const override {
    PointValue v;
    if constexpr (detail::has_replay<F>::value) {
      f_.replay(x, v.g, v.V);
    } else {
      double g[kMaxPieces] = {}, V[kMaxPieces] = {};
      f_(x, g, V);
      v.g = first_sum(g, layout_.g_term, layout_.g_pieces);
      v.V = layout_.v_pieces > 0 ? first_sum(V, layout_.v_term, layout_.v_pieces) : 0.0;
    }
    return v;
  }

 private:
  static unsigned bounded_mask(const Jet& p) {
    unsigned mask = 0;
    for (int j = 0; j < N; ++j)
      if (p.v[j].bounded()) mask |= 1u << j;
    return mask;
  }
  static Interval centred_value(const Interval& at_centre, const Jet& p, const Interval* dX, unsigned mask) {
    Interval r = at_centre;
    for (int j = 0; j < N; ++j)
      if (mask >> j & 1u) r = r + p.v[j] * dX[j];
    return r;
  }
  static Interval meet(const Interval& a, const Interval& b, BoxEnclosure& out) {
    if (a.hi() < b.lo() || b.hi() < a.lo()) {
      out.inconsistent = true;
      return a;
    }
    return Interval(std::max(a.lo(), b.lo()), std::min(a.hi(), b.hi()));
  }
  static Interval sum_terms(const Interval* enc, const int* term, int n, BoxEnclosure& out) {
    Interval total(0.0);
    for (int t = 0; t < n; ++t) {
      bool any = false;
      Interval e = Interval::entire();
      for (int p = 0; p < n; ++p)
        if (term[p] == t) {
          e = any ? meet(e, enc[p], out) : enc[p];
          any = true;
        }
      if (any) total = total + e;
    }
    return total;
  }
  static double first_sum(const double* v, const int* term, int n) {  // first alternative per term
    double total = 0.0;
    for (int t = 0; t < n; ++t)
      for (int p = 0; p < n; ++p)
        if (term[p] == t) {
          total += v[p];
          break;
        }
    return total;
  }

  F f_;
  bool centred_, natural_first_;
  PieceLayout layout_;
};

}  // namespace certify
}  // namespace ftstune
