#pragma once
// Conversions between src's Eigen types and gains and tests/paper_oracle.hpp's plain long double
// ones (kept out of the oracle so that it includes nothing of src).
#include "src/problem.hpp"
#include "tests/paper_oracle.hpp"

namespace ftstune::test {
inline oracle::V3 to_o(const Vec3d& v) { return {{v(0), v(1), v(2)}}; }
inline oracle::M3 to_o(const Mat3d& A) {
  oracle::M3 M;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M(i, j) = A(i, j);
  return M;
}
inline Vec3d to_e(const oracle::V3& v) { return Vec3d(double(v[0]), double(v[1]), double(v[2])); }
inline Mat3d to_e(const oracle::M3& M) {
  Mat3d A;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) A(i, j) = double(M(i, j));
  return A;
}
inline oracle::DiscreteGains to_o(const DiscreteGains& g) {
  return {g.p, g.beta, g.kappa, g.kl, g.Gamma, to_o(g.P), to_o(g.K)};
}
inline oracle::ContinuousGains to_o(const ContinuousGains& g) {
  return {g.p, g.kt, g.kp, g.kr, to_o(g.Pr), to_o(g.L), to_o(g.K)};
}
inline oracle::Vehicle to_o(const Plant& p) { return {p.m, p.g, to_o(p.J)}; }
}  // namespace ftstune::test
