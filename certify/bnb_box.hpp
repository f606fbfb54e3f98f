#pragma once
// One box of the interval branch and bound (certify/branch_and_bound.cpp): its place in the
// bisection tree (a path key), its evaluation (Runner: the enclosure, the verdict, the split
// coordinate, a counterexample's confirmation) and its outcome as a record, the unit the
// executor carries between processes. Internal to the branch and bound.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

#include "certify/branch_and_bound.hpp"
#include "exec/record.hpp"

namespace ftstune::certify::bnb {

using Key = std::array<std::uint64_t, 2>;  // path bits, most significant first

inline Key child_key(const Key& k, int depth, int side) {
  Key c = k;
  if (side) c[depth / 64] |= std::uint64_t(1) << (63 - depth % 64);
  return c;
}

struct Node {
  std::vector<double> lo, hi;
  int depth = 0;
  Key key{{0, 0}};
  int inherited = -1;  // index into the pending counterexample store, or -1
};

struct Outcome {
  bool evaluated = false;
  bool valid = false;
  bool inconsistent = false;
  Interval g = Interval::entire(), V = Interval::entire();
  Verdict verdict = Verdict::undecided;
  bool split = false;
  int split_dim = 0;
  bool has_ce = false;
  bool violated_everywhere = false;
  Counterexample ce;
};

class Runner {
 public:
  Runner(const BoxEvaluator& ev, const CertifyOptions& opt) : ev_(ev), opt_(opt), n_(ev.dimension()) {
    for (int j = 0; j < n_; ++j) root_width_.push_back(opt.upper[j] - opt.lower[j]);
  }

  bool confirm(const std::vector<double>& x, Counterexample& ce) const {
    const PointValue pv = ev_.evaluate_double(x.data());
    if (!(pv.g >= 0)) return false;
    if (opt_.use_v_min && !(pv.V > opt_.v_min)) return false;
    const BoxEnclosure e = ev_.enclose_point(x.data());
    if (!e.valid || !(e.g.lo() >= 0)) return false;
    if (opt_.use_v_min && !(e.V.lo() > opt_.v_min)) return false;
    ce.point = x;
    ce.g_double = pv.g;
    ce.V_double = pv.V;
    ce.g = e.g;
    ce.V = e.V;
    return true;
  }

  int widest_relative(const Node& nd, const std::vector<int>* among = nullptr) const {
    int best = -1;
    double bw = -1;
    for (int j = 0; j < n_; ++j) {
      if (among && std::find(among->begin(), among->end(), j) == among->end()) continue;
      if (!splittable(nd, j)) continue;
      const double w = root_width_[j] > 0 ? (nd.hi[j] - nd.lo[j]) / root_width_[j] : 0.0;
      if (w > bw) {
        bw = w;
        best = j;
      }
    }
    return best;
  }

  static constexpr double kUnboundedRatio = 1.0 / 64;

  double relative_width(const Node& nd, int j) const {
    return root_width_[j] > 0 ? (nd.hi[j] - nd.lo[j]) / root_width_[j] : 0.0;
  }

  static bool splittable(const Node& nd, int j) {
    const double m = Interval(nd.lo[j], nd.hi[j]).mid();
    return m > nd.lo[j] && m < nd.hi[j];
  }

  bool violated_on_box(const BoxEnclosure& e) const {
    return e.g.lo() >= 0 && (!opt_.use_v_min || e.V.lo() > opt_.v_min);
  }

  int choose_dim(const Node& nd, const BoxEnclosure& e) const {
    if (!e.valid || e.split_score.size() != static_cast<size_t>(n_)) return widest_relative(nd);
    std::vector<int> unbounded;
    for (int j = 0; j < n_; ++j)
      if (std::isinf(e.split_score[j]) && splittable(nd, j)) unbounded.push_back(j);
    if (!unbounded.empty()) {
      // Coordinates with an unbounded derivative first, unless they have become much
      // narrower (relatively) than the widest coordinate: near a singularity (z_K at
      // r = 0) halving them gains little, and the other coordinates must shrink too.
      const int ju = widest_relative(nd, &unbounded), jw = widest_relative(nd);
      if (relative_width(nd, ju) >= kUnboundedRatio * relative_width(nd, jw)) return ju;
    }
    int best = -1;
    double bs = -1;
    for (int j = 0; j < n_; ++j) {
      if (!splittable(nd, j) || std::isinf(e.split_score[j])) continue;
      if (e.split_score[j] > bs) {
        bs = e.split_score[j];
        best = j;
      }
    }
    if (best < 0) return widest_relative(nd);
    if (best >= 0 && bs <= 0) return widest_relative(nd);  // no information: widest
    return best;
  }

  /// Encloses g and V on the box and records in `o` that it was evaluated, whether the
  /// enclosure is usable, and (if so) its g and V.
  BoxEnclosure enclose(const Node& nd, Outcome& o) const {
    BoxEnclosure e = ev_.enclose(nd.lo.data(), nd.hi.data());
    o.evaluated = true;
    o.valid = e.valid && !e.inconsistent;
    o.inconsistent = e.inconsistent;
    if (o.valid) {
      o.g = e.g;
      o.V = e.V;
    }
    return e;
  }

  Outcome run(const Node& nd, const Counterexample* inherited, bool time_up) const {
    Outcome o;
    const CertifyLimits& L = opt_.limits;
    const bool can_split = nd.depth < L.max_depth;
    const bool refine = can_split && nd.depth < L.refine_refuted_depth;
    if (inherited) {  // a point of the parent's counterexample lies in this box
      o.has_ce = true;
      o.ce = *inherited;
      o.verdict = Verdict::refuted;
      if (!refine) return o;
      if (time_up) return o;  // a refuted leaf (not evaluated)
      const BoxEnclosure e = enclose(nd, o);
      if (o.valid && violated_on_box(e)) {
        o.violated_everywhere = true;
        return o;
      }
      o.split_dim = choose_dim(nd, e);
      o.split = o.split_dim >= 0;
      return o;
    }
    if (time_up) return o;  // undecided, not evaluated
    const BoxEnclosure e = enclose(nd, o);
    if (o.valid) {
      if (e.g.hi() < 0) {
        o.verdict = Verdict::certified;
        return o;
      }
      if (opt_.use_v_min && e.V.hi() <= opt_.v_min) {
        o.verdict = Verdict::excluded;
        return o;
      }
    }
    // Look for a counterexample: the midpoint, then the corner the linearisation points to.
    std::vector<double> x(n_);
    for (int j = 0; j < n_; ++j) x[j] = Interval(nd.lo[j], nd.hi[j]).mid();
    if (confirm(x, o.ce)) {
      o.has_ce = true;
    } else if (o.valid && e.gradient.size() == static_cast<size_t>(n_)) {
      bool moved = false;
      for (int j = 0; j < n_; ++j) {
        if (e.gradient[j] > 0) x[j] = nd.hi[j], moved = true;
        if (e.gradient[j] < 0) x[j] = nd.lo[j], moved = true;
      }
      if (moved && confirm(x, o.ce)) o.has_ce = true;
    }
    if (o.has_ce) {
      o.verdict = Verdict::refuted;
      if (o.valid && violated_on_box(e)) {
        o.violated_everywhere = true;
        return o;
      }
      if (refine) {
        o.split_dim = choose_dim(nd, e);
        o.split = o.split_dim >= 0;
      }
      return o;
    }
    if (can_split) {
      o.split_dim = choose_dim(nd, e);
      o.split = o.split_dim >= 0;
    }
    return o;  // undecided unless split
  }

 private:
  const BoxEvaluator& ev_;
  const CertifyOptions& opt_;
  int n_;
  std::vector<double> root_width_;
};

bool key_less(const Key& a, const Key& b) { return a[0] != b[0] ? a[0] < b[0] : a[1] < b[1]; }

// A box's outcome as a exec::Record (the figures: doubles travel as their IEEE bits
// through every executor): [code, g, V, then with a counterexample: ce.g, ce.V, g_double,
// V_double, point], each interval as its two bounds (copied as the object, so any bounds
// come back exactly). code = flags | verdict << 8 | (split_dim + 1) << 16 (split_dim >= -1,
// below 30), an integer < 2^53.
static_assert(std::is_trivially_copyable<Interval>::value && sizeof(Interval) == 2 * sizeof(double),
              "Interval is copied as two doubles");

inline void put_interval(std::vector<double>& f, const Interval& x) {
  double b[2];
  std::memcpy(b, &x, sizeof b);
  f.push_back(b[0]);
  f.push_back(b[1]);
}

inline Interval get_interval(const double* p) {
  Interval x;
  std::memcpy(static_cast<void*>(&x), p, sizeof x);  // trivially copyable (asserted above)
  return x;
}

inline exec::Record encode(const Outcome& o, int skipped) {
  exec::Record r;
  const std::uint64_t flags = std::uint64_t(o.evaluated) | std::uint64_t(o.valid) << 1 |
                              std::uint64_t(o.inconsistent) << 2 | std::uint64_t(o.split) << 3 |
                              std::uint64_t(o.has_ce) << 4 | std::uint64_t(o.violated_everywhere) << 5 |
                              std::uint64_t(skipped) << 6;
  const std::uint64_t code = flags | std::uint64_t(o.verdict) << 8 | std::uint64_t(o.split_dim + 1) << 16;
  r.figures.reserve(5 + (o.has_ce ? 6 + o.ce.point.size() : 0));
  r.figures.push_back(static_cast<double>(code));
  put_interval(r.figures, o.g);
  put_interval(r.figures, o.V);
  if (o.has_ce) {
    put_interval(r.figures, o.ce.g);
    put_interval(r.figures, o.ce.V);
    r.figures.push_back(o.ce.g_double);
    r.figures.push_back(o.ce.V_double);
    r.figures.insert(r.figures.end(), o.ce.point.begin(), o.ce.point.end());
  }
  return r;
}

/// The inverse of encode for a box of `n` coordinates; false if the record is malformed.
inline bool decode(const exec::Record& r, int n, Outcome& o, char& skipped) {
  const std::vector<double>& f = r.figures;
  if (f.size() < 5) return false;
  const std::uint64_t code = static_cast<std::uint64_t>(f[0]);
  o.evaluated = code & 1;
  o.valid = code >> 1 & 1;
  o.inconsistent = code >> 2 & 1;
  o.split = code >> 3 & 1;
  o.has_ce = code >> 4 & 1;
  o.violated_everywhere = code >> 5 & 1;
  skipped = static_cast<char>(code >> 6 & 3);
  o.verdict = static_cast<Verdict>(code >> 8 & 3);
  o.split_dim = static_cast<int>(code >> 16 & 0xff) - 1;
  o.g = get_interval(&f[1]);
  o.V = get_interval(&f[3]);
  if (!o.has_ce) return f.size() == 5;
  if (f.size() != 11 + static_cast<size_t>(n)) return false;
  o.ce.g = get_interval(&f[5]);
  o.ce.V = get_interval(&f[7]);
  o.ce.g_double = f[9];
  o.ce.V_double = f[10];
  o.ce.point.assign(f.begin() + 11, f.end());
  return true;
}

}  // namespace ftstune::certify::bnb
