#include "verify/basin.hpp"

#include <cmath>

#include "src/attitude_law.hpp"
#include "src/disturbance.hpp"
#include "src/interrupt.hpp"
#include "src/rollout.hpp"
#include "src/thread_pool.hpp"

namespace ftstune {

Mat3d haar_rotation(std::uint64_t seed, long index) {
  std::uint64_t state = Disturbance::splitmix64(seed ^ Disturbance::splitmix64(static_cast<std::uint64_t>(index)));
  double u[3];
  for (double& x : u) {
    state = Disturbance::splitmix64(state);
    x = static_cast<double>(state >> 11) * 0x1.0p-53;
  }
  const double a = std::sqrt(1 - u[0]), b = std::sqrt(u[0]);
  const Eigen::Quaterniond q(b * std::cos(2 * M_PI * u[2]), a * std::sin(2 * M_PI * u[1]), a * std::cos(2 * M_PI * u[1]),
                             b * std::sin(2 * M_PI * u[2]));
  return q.normalized().toRotationMatrix();
}

std::array<Mat3d, 4> morse_critical_points() {
  return {Mat3d::Identity(), Mat3d(Vec3d(1, -1, -1).asDiagonal()), Mat3d(Vec3d(-1, 1, -1).asDiagonal()),
          Mat3d(Vec3d(-1, -1, 1).asDiagonal())};
}

std::string critical_point_name(int i) {
  static const char* names[] = {"I", "diag(1,-1,-1)", "diag(-1,1,-1)", "diag(-1,-1,1)"};
  return names[i];
}

namespace {
enum Outcome : int { kFailed = -1, kNone = 4 };
struct Sample {
  int reached = kNone;  // 0..3, kNone, or kFailed
  bool into_N = false;
  std::string failure;
};
}  // namespace

AttitudeBasin attitude_basin(const Problem& pb, Scheme scheme, const AttitudeSampling& s) {
  AttitudeBasin out;
  out.count = s.count;
  out.seed = s.seed;
  if (s.count <= 0) return out;
  const NeighbourhoodN n = neighbourhood_of_identity(scheme == Scheme::discrete ? pb.discrete.K : pb.continuous.K,
                                                     s.s_max, s.psi_max);
  const Vec3d& K = scheme == Scheme::discrete ? pb.discrete.K : pb.continuous.K;
  const std::array<Mat3d, 4> C = morse_critical_points();
  std::vector<Sample> samples(static_cast<size_t>(s.count));
  ThreadPool pool(std::min(s.threads, s.count));
  pool.parallel_for(s.count, [&](int i) {
    throw_if_interrupted("the convergence over SO(3)");
    Problem p = pb;
    p.scenario.R0 = haar_rotation(s.seed, i);
    RolloutWorkspace<double> ws;
    ws.prepare(p);
    const RolloutResult res = rollout(p, scheme, ws);
    Sample& out_i = samples[i];
    if (!res.ok()) {
      out_i.reached = kFailed;
      out_i.failure = std::string(to_string(res.status)) + " at step " + std::to_string(res.step) + ": " +
                      res.status.message();
      return;
    }
    const long N = res.rows - 1;
    const Mat3d QN = ws.rows[N].Rd.transpose() * ws.rows[N].R;
    for (int j = 0; j < 4; ++j)
      if (attitude_error_angle(Mat3d(C[j].transpose() * QN)) < s.theta_reached) out_i.reached = j;
    out_i.into_N = true;
    for (long k = static_cast<long>(std::ceil(s.enter_by * N)); k <= N && out_i.into_N; ++k) {
      const auto& r = ws.rows[k];
      out_i.into_N = in_N_around_identity(Mat3d(r.Rd.transpose() * r.R), r.psi, K, n);
    }
  });
  for (int i = 0; i < s.count; ++i) {
    const Sample& x = samples[i];
    if (x.reached == kFailed) {
      ++out.failed;
      if (out.first_failure.empty()) out.first_failure = x.failure;
      if (out.failed_samples.size() < 10) out.failed_samples.push_back(i);
      continue;
    }
    out.into_N += x.into_N;
    if (x.reached == kNone) ++out.none;
    else ++out.reached[x.reached];
  }
  return out;
}

}  // namespace ftstune
