#pragma once
// A campaign's sample function: sample i of [campaign] is a problem drawn from
// (campaign seed, i) alone (initial attitude, angular velocity, position and velocity,
// vehicle mass and inertia, disturbances, the time grid), flown on the LGVI model or the
// CVODE plant, summarised (summarize) and judged by the pass criteria. A diverging or
// singular rollout is a sample with that status, never an exception.
//
// samples.csv, one row per sample in index order:
//   index, seed, the sampled values (value_names(): only the quantities that are sampled),
//   status, failure_step, final_position_error, final_attitude_error, settling_time,
//   dV_max, significant_increments, max_thrust, max_torque, critical_point,
//   one 0/1 column per criterion (1: met), pass (1: every criterion met)
// Numbers are the shortest text that reads back to the same double; NaN is "NaN".

#include <cstdint>
#include <string>
#include <vector>

#include "exec/record.hpp"
#include "campaign/settings.hpp"
#include "campaign/store.hpp"
#include "src/run_summary.hpp"
#include "src/step_record.hpp"

namespace ftstune::campaign {

/// The values drawn for one sample.
struct SampleDraw {
  std::uint64_t index = 0, seed = 0;
  Problem problem;             // the problem that flies it: written to worst/, simulate replays it
  std::vector<double> values;  // in the order of CampaignModel::value_names()
};

/// What one sample did.
struct SampleOutcome {
  RunSummary summary;
  std::uint64_t fail_bits = 0;  // bit c: criterion c of CampaignModel::criteria() failed
  int critical_point = -1;      // the critical point of <I − Q, K> the final Q is nearest: 0 = I,
                                // i = 1, 2, 3: the rotation by π about body axis e_i; −1: no complete row
};

/// The figures of a record, in this order (summary quantiles, the CDF, the worst ranking).
enum Figure : int { kFinalPositionError, kFinalAttitudeError, kSettlingTime, kDVMax, kMaxThrust, kMaxTorque, kFigures };

class CampaignModel {
 public:
  /// Throws ProblemError for settings the core cannot fly (e.g. a sampled grid the
  /// workspace refuses); the schema has checked everything else.
  CampaignModel(const Problem& base, const CampaignSettings& settings);

  const Problem& base() const { return base_; }
  const CampaignSettings& settings() const { return settings_; }
  /// The sampled-value columns (after index and seed).
  const std::vector<std::string>& value_names() const { return value_names_; }
  /// The criteria that are on, in bit order: completed, tracked, attitude_to_identity,
  /// inputs_within_limits, no_lyapunov_increase.
  const std::vector<std::string>& criteria() const { return criteria_; }
  static const std::vector<std::string>& figure_names();
  std::string csv_header() const;
  /// The campaign's identity for the store: N, seed, block size, header, criteria, figures,
  /// confidence, and `fingerprint` and `attachments` as given.
  CampaignSpec spec(const std::string& fingerprint, std::vector<Attachment> attachments) const;
  /// The time by which a sample must be tracked (criteria.track_by, or the shortest horizon).
  double track_by() const { return track_by_; }

  /// The draws of sample `index` (pure: a function of the settings and (seed, index)).
  SampleDraw draw(std::uint64_t index) const;
  /// Flies a draw with the settings' scheme and plant on `ws` (prepared here if it does not
  /// fit) and judges it.
  SampleOutcome fly(const SampleDraw& draw, RolloutWorkspace<double>& ws) const;
  /// The record (CSV row, fail bits, figures) of a flown draw.
  exec::Record record(const SampleDraw& draw, const SampleOutcome& outcome) const;
  /// draw + fly (on this thread's workspaces) + record: the sample function. Thread-safe.
  exec::Record evaluate(std::uint64_t index) const;

  /// Fly samples in SIMD lanes (the rollout engine, batch/engine.hpp: bitwise the scalar
  /// rollout) where they can: on the LGVI plant, with a lane workspace that pays
  /// (RolloutEngine::flies_in_lanes; longer horizons fly scalar). On by default; off: every
  /// sample through rollout(). Either way the records are the same bytes. Turning
  /// it on throws UsageError when the samples could fly in lanes but the kernel
  /// cannot be had ($FTSTUNE_SIMD_ISA naming no kernel of this build and CPU); by default
  /// such a model flies scalar.
  void set_lanes(bool on);
  /// The lanes a group of evaluate_group has (0: the samples fly one by one). The kernel is
  /// the best this CPU runs (or $FTSTUNE_SIMD_ISA's).
  int group_width() const;
  /// out[j] = evaluate(begin + j) for j < n: the samples of each time grid flown W at a time
  /// in lanes, then judged as fly() judges. Thread-safe.
  void evaluate_group(std::uint64_t begin, std::uint64_t n, exec::Record* out) const;

 private:
  Problem base_;
  CampaignSettings settings_;
  std::vector<std::string> value_names_, criteria_;
  std::vector<bool> integer_value_;  // written as an integer (drawn seeds)
  /// The judgement of a flown draw (criteria, critical point) from its rollout's rows in ws.
  SampleOutcome judge(const SampleDraw& d, const RolloutResult& res, const RolloutWorkspace<double>& ws) const;
  std::size_t grid_slot(const Problem& p) const;

  double track_by_ = 0;
  bool lanes_on_ = true;
  int lane_width_ = 0;      // the lanes of this CPU's kernel; 0: the samples cannot fly in lanes
  std::string lane_error_;  // why the kernel cannot be had (a bad $FTSTUNE_SIMD_ISA)
  std::uint64_t serial_ = 0;  // tells this thread's lane runners of one model from another's
  int bit_completed_ = -1, bit_tracked_ = -1, bit_attitude_ = -1, bit_inputs_ = -1, bit_lyapunov_ = -1;
};

/// The text of a number in samples.csv: the shortest that reads back exactly; "NaN", "inf".
std::string csv_number(double x);

}  // namespace ftstune::campaign
