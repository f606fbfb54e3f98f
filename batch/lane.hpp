#pragma once
// Batch<A, M>: one double per SIMD lane (W = 2 with SSE2, 4 with AVX2, 8 with AVX-512), usable
// as the scalar of fixed-size Eigen matrices, so the scalar-templated laws and plant of the
// core evaluate W rollouts in lock-step.
//
//   - Arithmetic (+ − × ÷, sqrt) is IEEE and lane-wise: lane i of a Batch expression is bitwise
//     the double expression, provided no FMA contraction (the build uses -ffp-contract=off) and
//     the same operation order. For the order inside Eigen's reductions and products see
//     `Eigen::internal::packet_traits<Batch>` below: Eigen is told that Batch vectorises exactly
//     like double does with SSE2 (packets of 2), so it picks the same traversal, hence the same
//     summation order, as the double code of the baseline build.
//   - Transcendentals: M = MathMode::exact evaluates pow and the attitude error angle with the
//     core's own algorithms on all lanes at once (src/pow_core.hpp, src/angle_core.hpp: the
//     scalar code runs the same operations) and calls the same libm function per lane as the
//     scalar code for sin, cos and so3_log's atan2 (outside the series regimes of src/so3.hpp,
//     where the scalar code calls them): bitwise equal to the scalar rollout.
//     M = MathMode::fast uses xsimd's vectorised versions (a few ulp per call; trajectories
//     drift, docs/speed.md).
//   - Comparisons return a Mask that does not convert to bool: every branch of code
//     instantiated with Batch must be written with any/all/none/where (src/lanes.hpp).
//
// Compiled only in the per-ISA kernel (batch/kernel.cpp), each with its own -m flags, inside
// its own shared library (see batch/CMakeLists.txt).

#include <xsimd/xsimd.hpp>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>

#include "src/lanes.hpp"
#include "src/pow_core.hpp"

namespace ftstune::simd {

enum class MathMode { exact, fast };

template <class A>
class Mask {
 public:
  using reg = xsimd::batch_bool<double, A>;
  static constexpr int lanes = static_cast<int>(reg::size);
  reg m;

  Mask() = default;
  Mask(bool b) : m(b) {}  // NOLINT: broadcast, like a bool constant
  Mask(const reg& r) : m(r) {}  // NOLINT

  bool lane(int i) const {
    alignas(64) bool b[lanes];
    m.store_aligned(b);
    return b[i];
  }
  std::uint32_t bits() const {
    alignas(64) bool b[lanes];
    m.store_aligned(b);
    std::uint32_t r = 0;
    for (int i = 0; i < lanes; ++i) r |= static_cast<std::uint32_t>(b[i]) << i;
    return r;
  }
  static Mask from_bits(std::uint32_t bits) {
    alignas(64) bool b[lanes];
    for (int i = 0; i < lanes; ++i) b[i] = (bits >> i) & 1u;
    return Mask(reg::load_aligned(b));
  }

  friend Mask operator&&(const Mask& a, const Mask& b) { return Mask(a.m && b.m); }
  friend Mask operator||(const Mask& a, const Mask& b) { return Mask(a.m || b.m); }
  friend Mask operator!(const Mask& a) { return Mask(!a.m); }
  friend bool any(const Mask& a) { return xsimd::any(a.m); }
  friend bool all(const Mask& a) { return xsimd::all(a.m); }
  friend bool none(const Mask& a) { return !xsimd::any(a.m); }
  friend bool lane_bit(const Mask& a, int i) { return a.lane(i); }
};

template <class A, MathMode M = MathMode::exact>
class Batch {
 public:
  using arch = A;
  using reg = xsimd::batch<double, A>;
  using mask = Mask<A>;
  static constexpr int lanes = static_cast<int>(reg::size);
  static constexpr MathMode math = M;
  reg v;

  Batch() = default;                         // uninitialised, like double
  Batch(double x) : v(x) {}                  // NOLINT: broadcast a constant
  explicit Batch(const reg& r) : v(r) {}

  static Batch load(const double* p) { return Batch(reg::load_unaligned(p)); }
  void store(double* p) const { v.store_unaligned(p); }
  double lane(int i) const {
    alignas(64) double a[lanes];
    v.store_aligned(a);
    return a[i];
  }
  void set_lane(int i, double x) {
    alignas(64) double a[lanes];
    v.store_aligned(a);
    a[i] = x;
    v = reg::load_aligned(a);
  }

  Batch& operator+=(const Batch& o) { v += o.v; return *this; }
  Batch& operator-=(const Batch& o) { v -= o.v; return *this; }
  Batch& operator*=(const Batch& o) { v *= o.v; return *this; }
  Batch& operator/=(const Batch& o) { v /= o.v; return *this; }
  friend Batch operator+(const Batch& a, const Batch& b) { return Batch(a.v + b.v); }
  friend Batch operator-(const Batch& a, const Batch& b) { return Batch(a.v - b.v); }
  friend Batch operator*(const Batch& a, const Batch& b) { return Batch(a.v * b.v); }
  friend Batch operator/(const Batch& a, const Batch& b) { return Batch(a.v / b.v); }
  friend Batch operator-(const Batch& a) { return Batch(-a.v); }
  friend Batch operator+(const Batch& a) { return a; }

  friend mask operator<(const Batch& a, const Batch& b) { return mask(a.v < b.v); }
  friend mask operator>(const Batch& a, const Batch& b) { return mask(a.v > b.v); }
  friend mask operator<=(const Batch& a, const Batch& b) { return mask(a.v <= b.v); }
  friend mask operator>=(const Batch& a, const Batch& b) { return mask(a.v >= b.v); }
  friend mask operator==(const Batch& a, const Batch& b) { return mask(a.v == b.v); }
  friend mask operator!=(const Batch& a, const Batch& b) { return mask(a.v != b.v); }

  // ---- elementary functions -------------------------------------------------------------
  friend Batch sqrt(const Batch& x) { return Batch(xsimd::sqrt(x.v)); }  // IEEE: = std::sqrt
  friend Batch abs(const Batch& x) { return Batch(xsimd::abs(x.v)); }    // exact
  friend mask isfinite(const Batch& x) { return mask(xsimd::isfinite(x.v)); }

  friend Batch pow(const Batch& x, const Batch& y) {
    if constexpr (M == MathMode::fast) {
      return Batch(xsimd::pow(x.v, y.v));
    } else {
      // ftstune's own pow (src/pow_core.hpp) on all lanes at once; lanes outside its domain
      // take std::pow, as the scalar pow_pos does
      mask ok;
      Batch r = powcore::pow_core<Batch, powcore::PowOps<Batch>>(x, y, ok);
      if (!all(ok)) {
        alignas(64) double a[lanes], b[lanes], c[lanes];
        x.v.store_aligned(a);
        y.v.store_aligned(b);
        r.v.store_aligned(c);
        for (int i = 0; i < lanes; ++i)
          if (!ok.lane(i)) c[i] = std::pow(a[i], b[i]);
        r = Batch(reg::load_aligned(c));
      }
      return r;
    }
  }
  friend Batch sin(const Batch& x) {
    if constexpr (M == MathMode::fast) {
      return Batch(xsimd::sin(x.v));
    } else {
      return per_lane(x, [](double t) { return std::sin(t); });
    }
  }
  friend Batch cos(const Batch& x) {
    if constexpr (M == MathMode::fast) {
      return Batch(xsimd::cos(x.v));
    } else {
      return per_lane(x, [](double t) { return std::cos(t); });
    }
  }
  /// sin and cos of the same argument (libm's sincos per lane in exact mode: what GCC calls
  /// for the scalar code's sin/cos pair).
  friend void sin_cos(const Batch& x, Batch& s, Batch& c) {
    if constexpr (M == MathMode::fast) {
      auto sc = xsimd::sincos(x.v);
      s = Batch(sc.first);
      c = Batch(sc.second);
    } else {
      alignas(64) double a[lanes], sa[lanes], ca[lanes];
      x.v.store_aligned(a);
      for (int i = 0; i < lanes; ++i) ::sincos(a[i], &sa[i], &ca[i]);
      s = Batch(reg::load_aligned(sa));
      c = Batch(reg::load_aligned(ca));
    }
  }
  friend Batch atan2(const Batch& y, const Batch& x) {
    if constexpr (M == MathMode::fast) {
      return Batch(xsimd::atan2(y.v, x.v));
    } else {
      alignas(64) double a[lanes], b[lanes];
      y.v.store_aligned(a);
      x.v.store_aligned(b);
      for (int i = 0; i < lanes; ++i) a[i] = std::atan2(a[i], b[i]);
      return Batch(reg::load_aligned(a));
    }
  }
  friend Batch exp(const Batch& x) {
    if constexpr (M == MathMode::fast) return Batch(xsimd::exp(x.v));
    else return per_lane(x, [](double t) { return std::exp(t); });
  }
  friend Batch log(const Batch& x) {
    if constexpr (M == MathMode::fast) return Batch(xsimd::log(x.v));
    else return per_lane(x, [](double t) { return std::log(t); });
  }

  // ---- branch helpers (src/lanes.hpp) ----------------------------------------------------
  friend Batch where(const mask& c, const Batch& a, const Batch& b) {
    return Batch(xsimd::select(c.m, a.v, b.v));
  }

 private:
  template <class F>
  static Batch per_lane(const Batch& x, F f) {
    alignas(64) double a[lanes];
    x.v.store_aligned(a);
    for (int i = 0; i < lanes; ++i) a[i] = f(a[i]);
    return Batch(reg::load_aligned(a));
  }
};

/// A law's status per lane: the first failure's code and static message (law_status_t<Batch>).
template <class A>
struct LaneStatus {
  static constexpr int lanes = Mask<A>::lanes;
  Mask<A> failed = Mask<A>(false);
  std::array<StatusCode, lanes> code{};
  std::array<const char*, lanes> msg{};
};
template <class A>
void fail_where(LaneStatus<A>& s, const Mask<A>& m, StatusCode code, const char* why) {
  const Mask<A> fresh = m && !s.failed;
  if (none(fresh)) return;
  const std::uint32_t b = fresh.bits();
  for (int i = 0; i < LaneStatus<A>::lanes; ++i)
    if ((b >> i) & 1u) {
      s.code[i] = code;
      s.msg[i] = why;
    }
  s.failed = s.failed || m;
}
template <class A>
Mask<A> ok_mask(const LaneStatus<A>& s) {
  return !s.failed;
}
/// The slow part of merge_failure: lanes `fresh` take s's code and message.
template <class A>
void merge_failure_lanes(LaneStatus<A>& into, const LaneStatus<A>& s, const Mask<A>& fresh) {
  const std::uint32_t b = fresh.bits();
  for (int i = 0; i < LaneStatus<A>::lanes; ++i)
    if ((b >> i) & 1u) {
      into.code[i] = s.code[i];
      into.msg[i] = s.msg[i];
    }
  into.failed = into.failed || s.failed;
}
template <class A>
__attribute__((always_inline)) inline Mask<A> merge_failure(LaneStatus<A>& into, const LaneStatus<A>& s) {
  const Mask<A> fresh = s.failed && !into.failed;
  if (!none(fresh)) merge_failure_lanes(into, s, fresh);  // rare: a lane fails
  return fresh;
}
template <class A>
StatusCode failure_code(const LaneStatus<A>& s, int l) {
  return s.code[static_cast<size_t>(l)];
}
template <class A>
const char* failure_text(const LaneStatus<A>& s, int l) {
  return s.msg[static_cast<size_t>(l)];
}

/// where() for fixed-size Eigen matrices of Batch: lane-wise select of every entry.
template <class A, MathMode M, int R, int C, int O, int MR, int MC>
Eigen::Matrix<Batch<A, M>, R, C, O, MR, MC> where(const Mask<A>& c,
                                                  const Eigen::Matrix<Batch<A, M>, R, C, O, MR, MC>& a,
                                                  const Eigen::Matrix<Batch<A, M>, R, C, O, MR, MC>& b) {
  Eigen::Matrix<Batch<A, M>, R, C, O, MR, MC> r;
  for (int i = 0; i < R * C; ++i) r(i) = where(c, a(i), b(i));
  return r;
}

}  // namespace ftstune::simd

namespace ftstune::powcore {

/// The lane operations of pow_core: 64-bit integer lanes beside the double lanes; table entries
/// loaded lane by lane (the same entries the scalar code loads).
template <class A, simd::MathMode Mode>
struct PowOps<simd::Batch<A, Mode>> {
  using T = simd::Batch<A, Mode>;
  using I = xsimd::batch<std::int64_t, A>;
  using M = typename T::mask;
  static constexpr int W = T::lanes;
  static I bits(const T& x) { return xsimd::bitwise_cast<I>(x.v); }
  static T from_bits(const I& i) { return T(xsimd::bitwise_cast<typename T::reg>(i)); }
  static I srl(const I& i, int n) {  // logical
    return xsimd::bitwise_cast<I>(xsimd::bitwise_cast<xsimd::batch<std::uint64_t, A>>(i) >> n);
  }
  static I shl(const I& i, int n) { return i << n; }
  static I add(const I& a, const I& b) { return a + b; }
  static I sub(const I& a, const I& b) { return a - b; }
  static I band(const I& a, const I& b) { return a & b; }
  static I bxor(const I& a, const I& b) { return a ^ b; }
  static I splat(std::int64_t c) { return I(c); }
  static T to_double(const I& i) { return T(xsimd::to_float(i)); }
  static T lookup(const double* table, const I& i) {
    alignas(64) std::int64_t idx[W];
    i.store_aligned(idx);
    alignas(64) double a[W];
    for (int l = 0; l < W; ++l) a[l] = table[idx[l]];
    return T(T::reg::load_aligned(a));
  }
  static void log_entry(const I& i, T& invc, T& logc, T& logctail) {
    alignas(64) std::int64_t idx[W];
    i.store_aligned(idx);
    alignas(64) double a[W], b[W], c[W];
    for (int l = 0; l < W; ++l) {
      const LogEntry& e = kLogTable[idx[l]];
      a[l] = e.invc, b[l] = e.logc, c[l] = e.logctail;
    }
    invc = T(T::reg::load_aligned(a));
    logc = T(T::reg::load_aligned(b));
    logctail = T(T::reg::load_aligned(c));
  }
  static void exp_entry(const I& j, T& tail, I& sbits) {
    alignas(64) std::int64_t idx[W], s[W];
    j.store_aligned(idx);
    alignas(64) double t[W];
    for (int l = 0; l < W; ++l) {
      const std::uint64_t u = kExpTable[2 * idx[l]];
      std::memcpy(&t[l], &u, sizeof u);
      s[l] = static_cast<std::int64_t>(kExpTable[2 * idx[l] + 1]);
    }
    tail = T(T::reg::load_aligned(t));
    sbits = I::load_aligned(s);
  }
};

}  // namespace ftstune::powcore

namespace ftstune {
template <class A, simd::MathMode M>
struct lane_traits<simd::Batch<A, M>> {
  static constexpr int lanes = simd::Batch<A, M>::lanes;
  static constexpr bool is_lane_type = true;
  using law_status = simd::LaneStatus<A>;
};
}  // namespace ftstune

// ---- Eigen ------------------------------------------------------------------------------------
// NumTraits: the costs are double's (1, 1, 1) on purpose: Eigen's unrolling decisions depend on
// them, and the summation order depends on those decisions.
namespace Eigen {
template <class A, ftstune::simd::MathMode M>
struct NumTraits<ftstune::simd::Batch<A, M>> : NumTraits<double> {
  using B = ftstune::simd::Batch<A, M>;
  typedef B Real;
  typedef B NonInteger;
  typedef B Nested;
  typedef B Literal;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 0,
    ReadCost = NumTraits<double>::ReadCost,
    AddCost = NumTraits<double>::AddCost,
    MulCost = NumTraits<double>::MulCost
  };
  static inline B epsilon() { return B(NumTraits<double>::epsilon()); }
  static inline B dummy_precision() { return B(NumTraits<double>::dummy_precision()); }
  static inline B highest() { return B(NumTraits<double>::highest()); }
  static inline B lowest() { return B(NumTraits<double>::lowest()); }
};

namespace internal {

// The mirror packet. The scalar (double) build of the core runs Eigen with SSE2: packets of two
// doubles (Packet2d), and for the 3- and 9-element objects of the core find_best_packet picks
// Packet2d with AVX and AVX-512 too. Which entries of a product or a reduction are computed by
// packet and which by the scalar loop, hence the order of the additions, follows from the packet
// size, the flags below and the NumTraits costs. Declaring for Batch a packet of two Batch values
// with Packet2d's traits makes Eigen take exactly the double code's path, so every lane adds in
// the same order as the scalar rollout. The packet operations are lane-wise and never fuse a
// multiply-add (Packet2d's pmadd is a multiply then an add without FMA, as in the baseline build).
template <class B>
struct MirrorPacket2 {
  B v[2];
  // Lane-wise operations, used by Eigen's generic padd/psub/pmul/pdiv/pnegate/pmadd
  // (pmadd = padd(pmul(a, b), c): a multiply then an add, as Packet2d's without FMA).
  friend MirrorPacket2 operator+(const MirrorPacket2& a, const MirrorPacket2& b) { return {{a.v[0] + b.v[0], a.v[1] + b.v[1]}}; }
  friend MirrorPacket2 operator-(const MirrorPacket2& a, const MirrorPacket2& b) { return {{a.v[0] - b.v[0], a.v[1] - b.v[1]}}; }
  friend MirrorPacket2 operator*(const MirrorPacket2& a, const MirrorPacket2& b) { return {{a.v[0] * b.v[0], a.v[1] * b.v[1]}}; }
  friend MirrorPacket2 operator/(const MirrorPacket2& a, const MirrorPacket2& b) { return {{a.v[0] / b.v[0], a.v[1] / b.v[1]}}; }
  friend MirrorPacket2 operator-(const MirrorPacket2& a) { return {{-a.v[0], -a.v[1]}}; }
};

#ifndef FTSTUNE_SIMD_NO_EIGEN_MIRROR  // defined only by the experiment that shows why it is needed
template <class A, ftstune::simd::MathMode M>
struct packet_traits<ftstune::simd::Batch<A, M>> : default_packet_traits {
  typedef MirrorPacket2<ftstune::simd::Batch<A, M>> type;
  typedef MirrorPacket2<ftstune::simd::Batch<A, M>> half;
  enum {
    Vectorizable = 1,
    AlignedOnScalar = 1,
    size = 2,
    HasHalfPacket = 0,
    HasCmp = 0,   // Packet2d: 1 (cwise comparisons of arrays; not in the core)
    HasDiv = 1,
    HasLog = 0,   // Packet2d: 1 (array log/exp; not in the core)
    HasExp = 0,
    HasSqrt = 1,
    HasRsqrt = 0,
    HasBlend = 0,
    HasFloor = 0,
    HasCeil = 0,
    HasRint = 0,
    HasAbs = 1,
    HasAbs2 = 1,
    HasMin = 0,   // Packet2d: 1 (cwiseMin/Max; not in the core)
    HasMax = 0,
    HasConj = 1,
    HasSetLinear = 0
  };
};
#endif

template <class B>
struct unpacket_traits<MirrorPacket2<B>> {
  typedef B type;
  typedef MirrorPacket2<B> half;
  enum { size = 2, alignment = Aligned16, vectorizable = true, masked_load_available = false, masked_store_available = false };
};

}  // namespace internal
}  // namespace Eigen

/// Eigen's packet functions for the mirror packet of one concrete Batch type B (full
/// specialisations, as Eigen's own arch files do). Invoke once per Batch type, at namespace scope.
#define FTSTUNE_EIGEN_MIRROR_PACKET(B)                                                                   \
  namespace Eigen {                                                                                      \
  namespace internal {                                                                                   \
  template <> EIGEN_STRONG_INLINE MirrorPacket2<B> pset1<MirrorPacket2<B>>(const B& a) { return {{a, a}}; } \
  template <> EIGEN_STRONG_INLINE MirrorPacket2<B> pload<MirrorPacket2<B>>(const B* p) { return {{p[0], p[1]}}; } \
  template <> EIGEN_STRONG_INLINE MirrorPacket2<B> ploadu<MirrorPacket2<B>>(const B* p) { return {{p[0], p[1]}}; } \
  template <> EIGEN_STRONG_INLINE void pstore<B, MirrorPacket2<B>>(B * p, const MirrorPacket2<B>& a) {    \
    p[0] = a.v[0];                                                                                       \
    p[1] = a.v[1];                                                                                       \
  }                                                                                                      \
  template <> EIGEN_STRONG_INLINE void pstoreu<B, MirrorPacket2<B>>(B * p, const MirrorPacket2<B>& a) {   \
    p[0] = a.v[0];                                                                                       \
    p[1] = a.v[1];                                                                                       \
  }                                                                                                      \
  template <> EIGEN_STRONG_INLINE MirrorPacket2<B> pgather<B, MirrorPacket2<B>>(const B* p, Index s) {    \
    return {{p[0], p[s]}};                                                                               \
  }                                                                                                      \
  template <> EIGEN_STRONG_INLINE void pscatter<B, MirrorPacket2<B>>(B * p, const MirrorPacket2<B>& a, Index s) { \
    p[0] = a.v[0];                                                                                       \
    p[s] = a.v[1];                                                                                       \
  }                                                                                                      \
  template <> EIGEN_STRONG_INLINE B pfirst<MirrorPacket2<B>>(const MirrorPacket2<B>& a) { return a.v[0]; } \
  /* Packet2d: _mm_add_sd(a, _mm_unpackhi_pd(a, a)) = a0 + a1 */                                         \
  template <> EIGEN_STRONG_INLINE B predux<MirrorPacket2<B>>(const MirrorPacket2<B>& a) { return a.v[0] + a.v[1]; } \
  template <> EIGEN_STRONG_INLINE B predux_mul<MirrorPacket2<B>>(const MirrorPacket2<B>& a) { return a.v[0] * a.v[1]; } \
  template <> EIGEN_STRONG_INLINE MirrorPacket2<B> pconj<MirrorPacket2<B>>(const MirrorPacket2<B>& a) { return a; } \
  template <> EIGEN_STRONG_INLINE MirrorPacket2<B> pabs<MirrorPacket2<B>>(const MirrorPacket2<B>& a) {    \
    return {{abs(a.v[0]), abs(a.v[1])}};                                                                 \
  }                                                                                                      \
  template <> EIGEN_STRONG_INLINE MirrorPacket2<B> psqrt<MirrorPacket2<B>>(const MirrorPacket2<B>& a) {   \
    return {{sqrt(a.v[0]), sqrt(a.v[1])}};                                                               \
  }                                                                                                      \
  template <> EIGEN_STRONG_INLINE MirrorPacket2<B> preverse<MirrorPacket2<B>>(const MirrorPacket2<B>& a) { \
    return {{a.v[1], a.v[0]}};                                                                           \
  }                                                                                                      \
  }                                                                                                      \
  }

