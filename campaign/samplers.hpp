#pragma once
// Deterministic randomness of a campaign: a per-sample seed that is a function of
// (campaign seed, sample index) alone, and the distributions a campaign draws its initial
// conditions and parameters from. The generator is the core's counter-based CounterRng
// (src/random.hpp), one stream per sampled quantity, so enabling one distribution does not
// change the draws of another.
//
// Nothing here uses <random>'s distributions, whose algorithms the standard leaves
// unspecified. Uniforms, boxes, balls and the Haar quaternion use only + − × ÷ and sqrt
// (correctly rounded in IEEE 754), so their values are bit-identical on any IEEE platform
// built without FMA contraction (the toolkit compiles with -std=c++17, which in GCC means
// -ffp-contract=off). The Gaussian (Box–Muller) needs log and cos, and
// haar_rotation_within needs sin: those are as reproducible as the platform's libm
// (identical for one binary and one glibc).

#include <cstdint>

#include "src/random.hpp"
#include "src/so3.hpp"

namespace ftstune::campaign {

/// The seed of sample `index` of a campaign: output number `index` (from 0) of a SplitMix64
/// generator started at splitmix64_mix(campaign_seed), by random access:
///   sample_seed(s, i) = mix(mix(s) + (i + 1)·γ).
/// It depends on (campaign_seed, index) only, never on threads, ranks or shards.
constexpr std::uint64_t sample_seed(std::uint64_t campaign_seed, std::uint64_t index) {
  return splitmix64(splitmix64_mix(campaign_seed) + index * kSplitMix64Gamma);
}

/// The stream of draws of one sampled quantity (`channel`) of the sample with this seed.
inline CounterRng sample_stream(std::uint64_t sample_seed, std::uint64_t channel) {
  return CounterRng(sample_seed, channel, 0);
}

/// Uniform on [lo, hi): lo + (hi − lo)·u.
inline double uniform(CounterRng& rng, double lo, double hi) { return lo + (hi - lo) * rng.uniform(); }
/// A point uniform in the box [−h, h) componentwise (h >= 0).
Vec3d uniform_in_box(CounterRng& rng, const Vec3d& half_width);
/// A point uniform in the closed ball of `radius` >= 0 about 0.
Vec3d uniform_in_ball(CounterRng& rng, double radius);
/// std ⊙ (three independent standard normals), std >= 0.
Vec3d gaussian3(CounterRng& rng, const Vec3d& std);
/// A unit vector uniform on the sphere S² (a ball point, normalised; the centre rejected).
Vec3d uniform_direction(CounterRng& rng);

/// A rotation vector (axis × angle) uniform, in the Euclidean sense, in the ball of radius
/// max_angle ∈ [0, π]: the rotation angle has density 3θ²/θm³. "Uniform in a ball of given
/// angle" read literally; for the Haar measure restricted to angles <= θm use
/// haar_rotation_within. Throws std::logic_error outside [0, π] (the schema keeps the settings inside).
Vec3d rotation_vector_in_ball(CounterRng& rng, double max_angle);

/// A unit quaternion (w, x, y, z) uniform on S³ (Marsaglia, Ann. Math. Stat. 43, 1972), sign
/// fixed so that w >= 0: a rotation uniform over SO(3) (Haar measure), angle density
/// (1 − cos θ)/π on [0, π].
Eigen::Vector4d uniform_quaternion(CounterRng& rng);
/// The Haar measure on SO(3) restricted to rotation angles <= max_angle ∈ (0, π]: the angle
/// by inverting F(θ) = (θ − sin θ)/(θm − sin θm) (bisection, 80 steps), the axis uniform on
/// S². Returned as a rotation vector. Throws std::logic_error outside (0, π] (the schema keeps the settings inside).
Vec3d haar_rotation_within(CounterRng& rng, double max_angle);

}  // namespace ftstune::campaign
