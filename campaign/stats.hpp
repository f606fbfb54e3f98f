#pragma once
// Statistics of a campaign: an exact binomial confidence interval and sample quantiles.

#include <cstdint>
#include <string>
#include <vector>

namespace ftstune::campaign {

/// A binomial proportion with its confidence interval.
struct ProportionInterval {
  double estimate = 0;    ///< k / n
  double lower = 0;       ///< lower end; 0 when k == 0
  double upper = 1;       ///< upper end; 1 when k == n
  double confidence = 0;  ///< two-sided level 1 − α
};

/// The exact two-sided Clopper–Pearson interval (Biometrika 26, 1934) for k events in n
/// trials at level 1 − α, from quantiles of the beta distribution (Boost.Math):
///   lower = B⁻¹(α/2; k, n − k + 1)    (0 if k = 0),
///   upper = B⁻¹(1 − α/2; k + 1, n − k) (1 if k = n),
/// equivalently P(X >= k | lower) = α/2 and P(X <= k | upper) = α/2 for X ~ Bin(n, p).
/// Throws std::logic_error if n == 0, k > n or confidence is not in (0, 1).
ProportionInterval clopper_pearson(std::uint64_t k, std::uint64_t n, double confidence = 0.95);

/// The sample quantile of type 7 (Hyndman & Fan, Am. Stat. 50, 1996; R's and NumPy's
/// default) of `sorted` (ascending, no NaN) at probability p ∈ [0, 1]:
///   h = (n − 1)p,  Q(p) = x[⌊h⌋] + (h − ⌊h⌋)(x[⌊h⌋ + 1] − x[⌊h⌋])   (0-based),
/// so Q(0) = min, Q(1) = max. Throws std::logic_error if `sorted` is empty or p is
/// outside [0, 1].
double quantile_type7_sorted(const std::vector<double>& sorted, double p);

/// Type-7 quantiles of `values` at each of `probs`; NaNs are dropped first (the summary
/// reports how many). Sorts a copy. Throws as quantile_type7_sorted if no value is left.
std::vector<double> quantiles_type7(std::vector<double> values, const std::vector<double>& probs);

/// The shortest decimal text that reads back to exactly `x` (std::to_chars), as JSON
/// wants it: "null" for NaN and ±infinity.
std::string json_number(double x);

}  // namespace ftstune::campaign
