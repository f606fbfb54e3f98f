#pragma once
// Branch helpers for code that runs on a plain scalar (double, ceres::Jet, Taylor2) and on a
// SIMD lane type (one rollout per lane, batch/lane.hpp). A comparison of lane types yields a
// mask with one answer per lane, and the code states what each lane does:
//
//   const mask_t<T> pos = x > T(0);                 // bool for a plain scalar
//   if (none(pos)) return T(0);                     // uniform cases: one branch only
//   if (all(pos)) return pow(x, q);
//   return where(pos, T(pow(where(pos, x, T(1)), q)), T(0));   // mixed lanes: both, selected
//
// For a plain scalar a mask is `bool`, any/all/none are the identity (or its negation), the
// mixed case is unreachable and `where` is the ternary: the control flow and every operation on
// double are those of the code before, so double (and Jet, Taylor2) results are bitwise
// unchanged (tests/baseline: trajectories against the core before this header). Inputs of a
// branch a lane does not take are replaced by a benign value (the `where(pos, x, T(1))` above)
// so that no lane evaluates a function outside its domain.
//
// A lane type specialises lane_traits and provides, found by ADL: any/all/none(mask),
// where(mask, a, b) for its scalar and for fixed-size Eigen matrices of it, isfinite(x)
// returning a mask, and a law_status type (a status per lane, see fail_where).

#include <cmath>
#include <type_traits>
#include <utility>

#include <Eigen/Core>

#include "src/status.hpp"

namespace ftstune {

/// What the code needs to know about a scalar type T. Plain scalars: one lane, bool masks,
/// the Status of the scalar code.
template <class T, class Enable = void>
struct lane_traits {
  static constexpr int lanes = 1;
  static constexpr bool is_lane_type = false;
  using law_status = Status;
};

template <class T>
inline constexpr bool is_lane_type_v = lane_traits<T>::is_lane_type;

/// The type of a comparison of two T: bool for plain scalars, a lane mask for a lane type.
template <class T>
using mask_t = decltype(std::declval<const T&>() < std::declval<const T&>());

/// A law's status: Status for plain scalars, one (code, static message) per lane for lane types.
template <class T>
using law_status_t = typename lane_traits<T>::law_status;

constexpr bool any(bool m) { return m; }
constexpr bool all(bool m) { return m; }
constexpr bool none(bool m) { return !m; }

/// c ? a : b, for scalars and Eigen objects alike (lane types overload it per lane).
template <class X>
X where(bool c, const X& a, const X& b) {
  return c ? a : b;
}

/// A failure where `m` holds and the status is still ok (the first failure is kept).
inline void fail_where(Status& s, bool m, StatusCode code, const char* why) {
  if (m && s.ok()) s = Status::failure(code, why);
}

/// The lanes whose status is ok (a plain scalar: status.ok()).
inline bool ok_mask(const Status& s) { return s.ok(); }

/// Lanes failing in `s` and not in `into` take s's failure (the first failure of a lane is
/// kept); returns those lanes.
inline bool merge_failure(Status& into, const Status& s) {
  if (!into.ok() || s.ok()) return false;
  into = s;
  return true;
}

/// Lane l's failure code, and its static message (nullptr: the status owns its message).
inline StatusCode failure_code(const Status& s, int) { return s.code; }
inline const char* failure_text(const Status&, int) { return nullptr; }

/// Every coefficient finite, per lane (a plain scalar: all_finite).
template <class D>
mask_t<typename D::Scalar> finite_mask(const Eigen::MatrixBase<D>& X) {
  using std::isfinite;
  mask_t<typename D::Scalar> m = isfinite(X(0));
  for (Eigen::Index i = 1; i < X.size(); ++i) m = m && isfinite(X(i));
  return m;
}

/// A T whose lane l is f(l), a double (a plain scalar: T(f(0))): per-lane data of a lane type
/// (each lane's problem) from the doubles of each lane.
template <class T, class F>
T from_lanes(F&& f) {
  if constexpr (is_lane_type_v<T>) {
    T r(0.0);
    for (int l = 0; l < lane_traits<T>::lanes; ++l) r.set_lane(l, f(l));
    return r;
  } else {
    return T(f(0));
  }
}

/// A mask whose lane l is f(l), a bool (a plain scalar: f(0)).
template <class T, class F>
mask_t<T> mask_from_lanes(F&& f) {
  if constexpr (is_lane_type_v<T>) {
    return from_lanes<T>([&](int l) { return f(l) ? 1.0 : 0.0; }) > T(0);
  } else {
    return f(0);
  }
}

/// A fixed-size matrix of T whose lane l is f(l), a matrix of double (a plain scalar: f(0)).
template <class T, int R, int C, class F>
Eigen::Matrix<T, R, C> matrix_from_lanes(F&& f) {
  if constexpr (is_lane_type_v<T>) {
    Eigen::Matrix<T, R, C> out = Eigen::Matrix<T, R, C>::Constant(T(0.0));
    for (int l = 0; l < lane_traits<T>::lanes; ++l) {
      const Eigen::Matrix<double, R, C> v = f(l);
      for (Eigen::Index i = 0; i < v.size(); ++i) out(i).set_lane(l, v(i));
    }
    return out;
  } else {
    return Eigen::Matrix<double, R, C>(f(0)).template cast<T>();
  }
}

/// Lane l of a mask (a plain scalar: the bool itself).
inline bool lane_of(bool m, int) { return m; }
template <class M>
auto lane_of(const M& m, int l) -> decltype(m.lane(l)) {
  return m.lane(l);
}

/// s = sin(x), c = cos(x); a lane type overloads it (sincos per lane).
template <class T>
void sin_cos(const T& x, T& s, T& c) {
  using std::cos;
  using std::sin;
  s = sin(x);
  c = cos(x);
}

}  // namespace ftstune
