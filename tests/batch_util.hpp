#pragma once
// What the batch tests share: each lane of a batch run compared field by field (bitwise) with
// the scalar rollout of the same sample, on every kernel this CPU runs.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "batch/batch_rollout.hpp"
#include "src/rollout.hpp"
#include "tests/test_util.hpp"

namespace ftstune::batch_test {

using namespace ftstune;
using namespace ftstune::batch;


struct Sample {
  RigidBodyState<double> x0;
  DiscreteGains g;
};

inline bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b)); }
template <class M>
long differing(const M& a, const M& b) {
  long n = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) n += !same(a(i), b(i));
  return n;
}

/// Number of differing values between the batch lane's rows and the scalar rollout's.
inline long compare_rows(const StepRecord<double>& a, const StepRecord<double>& b, bool state_only) {
  long n = differing(a.b, b.b) + differing(a.v, b.v) + differing(a.R, b.R) + differing(a.Omega, b.Omega);
  n += differing(a.bd, b.bd) + differing(a.vd, b.vd);  // the reference, in every row
  n += a.k != b.k || a.t != b.t;
  if (state_only) return n;
  n += a.clipped != b.clipped;
  n += differing(a.phi, b.phi) + differing(a.tau, b.tau) + differing(a.Rd, b.Rd) + differing(a.Omegad, b.Omegad) +
       differing(a.omega, b.omega) + differing(a.psi, b.psi) + differing(a.l, b.l) + differing(a.tau_applied, b.tau_applied);
  for (auto [x, y] : {std::pair{a.f, b.f}, {a.Phi, b.Phi}, {a.V_pos, b.V_pos}, {a.V_l, b.V_l}, {a.V_psi, b.V_psi},
                      {a.V_morse, b.V_morse}, {a.V_ct, b.V_ct}, {a.att_err, b.att_err}, {a.f_applied, b.f_applied}})
    n += !same(x, y);
  return n;
}

struct Tally {
  long ok = 0, failed = 0;
  std::vector<long> fail_steps;
};

/// Runs the samples through the batch (lanes at a time) and one by one through rollout();
/// requires identical results and rows.
inline Tally check_against_scalar(const Problem& pb, const std::vector<Sample>& samples, const BatchOptions& opt,
                           Scheme scheme = Scheme::discrete) {
  auto runner = make_batch_runner(pb, scheme, opt);
  const int W = runner->lanes();
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  std::vector<StepRecord<double>> rows(static_cast<size_t>(pb.steps() + 1));
  std::vector<RigidBodyState<double>> x0(static_cast<size_t>(W));
  std::vector<DiscreteGains> gains(static_cast<size_t>(W));
  std::vector<RolloutResult> res(static_cast<size_t>(W));
  Tally t;
  for (size_t first = 0; first < samples.size(); first += static_cast<size_t>(W)) {
    const int count = static_cast<int>(std::min<size_t>(static_cast<size_t>(W), samples.size() - first));
    for (int i = 0; i < count; ++i) {
      x0[static_cast<size_t>(i)] = samples[first + static_cast<size_t>(i)].x0;
      gains[static_cast<size_t>(i)] = samples[first + static_cast<size_t>(i)].g;
    }
    runner->run(x0.data(), gains.data(), count, res.data());
    for (int i = 0; i < count; ++i) {
      const Sample& s = samples[first + static_cast<size_t>(i)];
      const RolloutResult r = rollout<double>(closed_loop_model<double>(pb, scheme, pb.plant, s.g, pb.continuous),
                                              s.x0, ws, opt.reuse_predictions);
      const RolloutResult& b = res[static_cast<size_t>(i)];
      INFO("isa " << to_string(runner->isa()) << " sample " << first + static_cast<size_t>(i) << ": scalar "
                  << to_string(r.status) << " '" << r.status.message() << "' step " << r.step << ", batch "
                  << to_string(b.status) << " '" << b.status.message() << "' step " << b.step);
      REQUIRE(b.status.code == r.status.code);
      REQUIRE(b.status.message() == r.status.message());
      REQUIRE(b.step == r.step);
      REQUIRE(b.rows == r.rows);
      REQUIRE(b.state_rows == r.state_rows);
      runner->copy_rows(i, 0, r.state_rows, rows.data());
      long diff = 0;
      for (long k = 0; k < r.state_rows; ++k) diff += compare_rows(rows[static_cast<size_t>(k)], ws.rows[static_cast<size_t>(k)], k >= r.rows);
      CHECK(diff == 0);
      if (r.ok()) ++t.ok;
      else {
        ++t.failed;
        t.fail_steps.push_back(r.step);
      }
    }
  }
  return t;
}

inline std::vector<Sample> varied_samples(const Problem& pb, int n, std::uint64_t seed, double spread) {
  test::Rng rng{seed};
  std::vector<Sample> out;
  for (int i = 0; i < n; ++i) {
    Sample s;
    s.x0 = initial_state<double>(pb);
    s.x0.b += rng.vec(spread);
    s.x0.v += rng.vec(spread);
    s.x0.R = s.x0.R * so3_exp(rng.vec(0.8));
    s.x0.Omega += rng.vec(0.5);
    s.g = pb.discrete;
    s.g.p = rng.uniform(1.1, 1.6);
    s.g.kl = rng.uniform(0.01, 0.8);
    s.g.beta = rng.uniform(0.005, 0.05);
    s.g.kappa = rng.uniform(0.005, 0.05);
    s.g.Gamma = rng.uniform(0.05, 0.3);
    out.push_back(s);
  }
  return out;
}

inline std::vector<std::string> isas() {
  std::vector<std::string> out;
  for (Isa i : available_isas()) out.push_back(to_string(i));
  return out;
}


/// Flies `pbs` through runner.run_problems, W at a time, and each through rollout(pb, scheme);
/// requires the same results and rows. Returns the number that ended ok.
inline long check_problems_against_scalar(BatchRunner& runner, const std::vector<Problem>& pbs, Scheme scheme,
                                          const std::string& isa) {
  const int W = runner.lanes();
  RolloutWorkspace<double> ws;
  ws.prepare(pbs.front());
  std::vector<StepRecord<double>> rows(static_cast<size_t>(pbs.front().steps() + 1));
  std::vector<RolloutResult> res(static_cast<size_t>(W));
  long ok = 0;
  for (size_t first = 0; first < pbs.size(); first += static_cast<size_t>(W)) {
    const int count = static_cast<int>(std::min<size_t>(static_cast<size_t>(W), pbs.size() - first));
    std::vector<const Problem*> ptr;
    for (int i = 0; i < count; ++i) ptr.push_back(&pbs[first + static_cast<size_t>(i)]);
    runner.run_problems(ptr.data(), count, res.data());
    for (int i = 0; i < count; ++i) {
      const RolloutResult r = rollout(*ptr[static_cast<size_t>(i)], scheme, ws);
      const RolloutResult& b = res[static_cast<size_t>(i)];
      INFO("isa " << isa << " scheme " << to_string(scheme) << " problem " << first + static_cast<size_t>(i)
                  << ": scalar '" << r.status.message() << "' step " << r.step << ", batch '" << b.status.message()
                  << "' step " << b.step);
      REQUIRE(b.status.code == r.status.code);
      REQUIRE(b.status.message() == r.status.message());
      REQUIRE(b.step == r.step);
      REQUIRE(b.rows == r.rows);
      REQUIRE(b.state_rows == r.state_rows);
      runner.copy_rows(i, 0, r.state_rows, rows.data());
      long diff = 0;
      for (long k = 0; k < r.state_rows; ++k)
        diff += compare_rows(rows[static_cast<size_t>(k)], ws.rows[static_cast<size_t>(k)], k >= r.rows);
      CHECK(diff == 0);
      ok += r.ok();
    }
  }
  return ok;
}

}  // namespace ftstune::batch_test
