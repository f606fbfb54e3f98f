// SO(3) maps: round trips exp∘log and log∘exp for θ → 0, θ near π and random
// rotation vectors (fixed seed), for double and for ceres::Jet.
#include <ceres/jet.h>

#include <catch2/catch.hpp>
#include <random>

#include "src/disturbance.hpp"
#include "tests/test_util.hpp"
#include "src/so3.hpp"

using namespace ftstune;
using Jet3 = ceres::Jet<double, 3>;

namespace {
// Portable fixed-seed rotation vectors with angle in (0, π).
std::vector<Vec3d> random_rotvecs(int n, std::uint64_t seed) {
  std::vector<Vec3d> out;
  test::Rng rng{seed};
  while (static_cast<int>(out.size()) < n) {
    const Vec3d x = rng.vec(1.0);
    if (x.norm() < 1.0 && x.norm() > 1e-3) out.push_back(x * (M_PI - 1e-3));
  }
  return out;
}
std::vector<Vec3d> special_rotvecs() {
  std::vector<Vec3d> v;
  const Vec3d axis = Vec3d(0.3, -0.5, 0.8).normalized();
  for (double th : {0.0, 1e-300, 1e-12, 1e-8, 1e-5, 1e-4, 1e-3, 0.5, 2.0, 3.0, M_PI - 1e-3,
                    M_PI - 1e-6, M_PI - 1e-9})
    v.push_back(th * axis);
  v.push_back(Vec3d(M_PI - 1e-7, 0, 0));
  v.push_back(Vec3d(0, 0, 1e-9));
  return v;
}
}  // namespace

TEST_CASE("hat is the cross product and vee inverts it", "[so3]") {
  const Vec3d x(0.3, -1.2, 2.5), y(-0.7, 0.4, 1.1);
  CHECK((hat(x) * y - x.cross(y)).norm() < 1e-15);
  CHECK((vee(hat(x)) - x).norm() == 0.0);
  CHECK((hat(x) + hat(x).transpose()).norm() == 0.0);
}

TEST_CASE("exp lands on SO(3)", "[so3]") {
  for (const Vec3d& w : random_rotvecs(200, 7)) {
    const Mat3d R = so3_exp(w);
    CHECK(orthogonality_error(R) < 1e-14);
    CHECK(std::fabs(R.determinant() - 1.0) < 1e-14);
  }
}

TEST_CASE("log(exp(w)) = w for |w| < π, including θ → 0 and θ → π", "[so3]") {
  std::vector<Vec3d> ws = random_rotvecs(500, 42);
  for (const Vec3d& w : special_rotvecs()) ws.push_back(w);
  for (const Vec3d& w : ws) {
    const Vec3d w2 = so3_log(so3_exp(w));
    const double theta = w.norm();
    // near π the angle is recovered to ~ε/(π − θ) relative: the skew part vanishes there
    const double tol = 1e-14 * std::max(1.0, theta) + (theta > 3.0 ? 4e-16 / (M_PI - theta) : 0.0);
    INFO("w = " << w.transpose() << ", |w2 - w| = " << (w2 - w).norm());
    CHECK((w2 - w).norm() <= tol);
  }
}

TEST_CASE("exp(log(R)) = R, including R = I and rotations by π", "[so3]") {
  std::vector<Mat3d> Rs;
  for (const Vec3d& w : random_rotvecs(300, 9)) Rs.push_back(so3_exp(w));
  Rs.push_back(Mat3d::Identity());
  Rs.push_back(Vec3d(1, -1, -1).asDiagonal());
  Rs.push_back(Vec3d(-1, 1, -1).asDiagonal());
  Rs.push_back(Vec3d(-1, -1, 1).asDiagonal());
  const Vec3d n = Vec3d(1, 2, -2).normalized();
  Rs.push_back(2 * n * n.transpose() - Mat3d::Identity());  // rotation by exactly π about n
  for (const Mat3d& R : Rs) {
    const Vec3d w = so3_log(R);
    INFO("R =\n" << R);
    CHECK(w.norm() <= M_PI + 1e-15);
    CHECK((so3_exp(w) - R).norm() < 1e-14);
  }
}

TEST_CASE("attitude error angle (96) equals |log Q| and is accurate near 0", "[so3]") {
  for (const Vec3d& w : random_rotvecs(200, 3)) {
    CHECK(std::fabs(attitude_error_angle(so3_exp(w)) - w.norm()) < 1e-13);
  }
  for (double th : {1e-12, 1e-9, 1e-6}) {
    const Mat3d Q = so3_exp(Vec3d(0, th, 0));
    CHECK(std::fabs(attitude_error_angle(Q) - th) <= 1e-15 * th + 1e-300);
  }
  CHECK(attitude_error_angle(Mat3d(Mat3d::Identity())) == 0.0);
  CHECK(std::fabs(attitude_error_angle(Mat3d(Vec3d(1, -1, -1).asDiagonal())) - M_PI) < 1e-15);
}

TEST_CASE("Jet passes through exp and log: values match double, d log(exp(w))/dw = I", "[so3][jet]") {
  // |w| < 3: nearer π the log's conditioning (~1/(π − θ)) is tested in double above
  std::vector<Vec3d> ws;
  for (const Vec3d& w : random_rotvecs(150, 11))
    if (w.norm() < 3.0) ws.push_back(w);
  for (const Vec3d& w : special_rotvecs())
    if (w.norm() < 3.0) ws.push_back(w);
  for (const Vec3d& w : ws) {
    Vec3<Jet3> wj;
    for (int i = 0; i < 3; ++i) wj(i) = Jet3(w(i), i);
    const Mat3<Jet3> Rj = so3_exp(wj);
    const Vec3<Jet3> back = so3_log(Rj);
    const Mat3d R = so3_exp(w);
    Eigen::Matrix3d D;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) CHECK(std::fabs(Rj(i, j).a - R(i, j)) < 1e-15);
      CHECK(std::fabs(back(i).a - w(i)) < 1e-14);
      D.row(i) = back(i).v.transpose();
    }
    INFO("w = " << w.transpose() << "\nd log(exp(w))/dw =\n" << D);
    CHECK(D.allFinite());
    CHECK((D - Mat3d::Identity()).norm() < 1e-9);
  }
}

TEST_CASE("Jet derivative of exp matches central differences", "[so3][jet]") {
  for (const Vec3d& w : {Vec3d(0.3, -0.2, 0.9), Vec3d(1e-6, 0, 0), Vec3d::Zero().eval()}) {
    Vec3<Jet3> wj;
    for (int i = 0; i < 3; ++i) wj(i) = Jet3(w(i), i);
    const Mat3<Jet3> Rj = so3_exp(wj);
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-6;
      Vec3d wp = w, wm = w;
      wp(k) += h;
      wm(k) -= h;
      const Mat3d dR = (so3_exp(wp) - so3_exp(wm)) / (2 * h);
      for (int i = 0; i < 9; ++i) CHECK(std::fabs(Rj(i).v(k) - dR(i)) < 1e-8);
    }
  }
}
