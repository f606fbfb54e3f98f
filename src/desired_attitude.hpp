#pragma once
// Desired attitude from the outer loop's force vector (sections 2.2 and 8):
//   b3d = φ/|φ|,  b2d = (b3d × b1c)/|b3d × b1c|,  R_d = [b2d × b3d, b2d, b3d],
// and the thrust magnitude the underactuated plant applies along R e3.

#include "src/lanes.hpp"
#include "src/names.hpp"
#include "src/so3.hpp"
#include "src/status.hpp"

namespace ftstune {

enum class ThrustMode { norm, projection };
template <>
struct EnumNames<ThrustMode> {
  static constexpr std::pair<ThrustMode, const char*> list[] = {{ThrustMode::norm, "norm"},
                                                                {ThrustMode::projection, "projection"}};
};

template <class T>
struct DesiredAttitude {
  Mat3<T> Rd = Mat3<T>::Identity();
  law_status_t<T> status;  // singular when |φ| = 0 or b3d ∥ b1c (no attitude defined)

  static constexpr const char* kUndefined = "desired attitude undefined (|phi| = 0 or b3d parallel to heading)";
};

/// `heading` is b1c (double, or Taylor2 when it turns with time).
template <class T, class H>
DesiredAttitude<T> desired_attitude(const Vec3<T>& phi, const Vec3<H>& heading) {
  using std::sqrt;
  DesiredAttitude<T> out;
  T n2 = phi.squaredNorm();
  Vec3<T> dir = phi;
  const mask_t<T> extreme = !(n2 > T(0)) || !(n2 < T(1e300));
  if (any(extreme)) {
    // |φ|² under- or overflows though φ may be a fine direction: rescale by its largest entry
    // (only here, so ordinary runs keep every bit)
    T big = T(0);
    for (int i = 0; i < 3; ++i) {
      using std::abs;
      big = where(abs(phi(i)) > big, T(abs(phi(i))), big);
    }
    const mask_t<T> rescale = extreme && big > T(0);
    if (any(rescale)) {
      dir = where(rescale, Vec3<T>(phi / where(rescale, big, T(1))), dir);
      n2 = where(rescale, T(dir.squaredNorm()), n2);
    }
  }
  mask_t<T> undefined = !(n2 > T(0)) || !(n2 < T(1e300));
  fail_where(out.status, undefined, StatusCode::singular, DesiredAttitude<T>::kUndefined);
  if (all(undefined)) return out;
  const Vec3<T> b3 = dir / sqrt(where(undefined, T(1), n2));
  const Vec3<T> c = b3.cross(heading.template cast<T>());
  const T c2 = c.squaredNorm();
  fail_where(out.status, !(c2 > T(0)), StatusCode::singular, DesiredAttitude<T>::kUndefined);
  undefined = undefined || !(c2 > T(0));
  if (all(undefined)) return out;
  const Vec3<T> b2 = c / sqrt(where(undefined, T(1), c2));
  out.Rd.col(0) = b2.cross(b3);
  out.Rd.col(1) = b2;
  out.Rd.col(2) = b3;
  if (any(undefined)) out.Rd = where(undefined, Mat3<T>(Mat3<T>::Identity()), out.Rd);
  return out;
}

/// f = |φ| (norm: the paper's "the magnitude of this vector is the control input f")
/// or f = φᵀ R e3 (projection, as in geometric control; can be negative).
template <class T>
T thrust_magnitude(const Vec3<T>& phi, const Mat3<T>& R, ThrustMode mode) {
  using std::sqrt;
  if (mode == ThrustMode::norm) return sqrt(phi.squaredNorm());
  return phi.dot(R.col(2));
}

}  // namespace ftstune
