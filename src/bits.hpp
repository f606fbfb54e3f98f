#pragma once
// Equality of the bits of numbers (+0 and −0 differ, a NaN equals its own bits): what makes two
// inputs give the same bits everywhere, e.g. two references whose samples a rollout shares.

#include <cstring>

#include <Eigen/Core>

namespace ftstune {

inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

template <class DA, class DB>
bool same_bits(const Eigen::MatrixBase<DA>& a, const Eigen::MatrixBase<DB>& b) {
  for (Eigen::Index i = 0; i < a.size(); ++i)
    if (!same_bits(double(a(i)), double(b(i)))) return false;
  return true;
}

}  // namespace ftstune
