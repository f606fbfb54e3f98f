#pragma once
// The batch rollout: W closed-loop rollouts in lock-step, one per SIMD lane, each bitwise equal
// to rollout() of the same sample (BatchMath::exact): the closed loop's own step
// (src/step_kernel.hpp) on a lane type, so every feature of the scalar rollout runs in lanes
// (both schemes, sensor noise, actuator saturation, lag and delay, disturbances). ISA-neutral:
// this is what baseline code includes. The lanes run in a kernel library compiled for one ISA
// (libftstune_batch_<isa>.so, batch/kernel.cpp); make_batch_runner() picks at run time the best
// one this CPU supports, so the same executable runs (with fewer lanes) on a CPU without
// AVX-512 or AVX2 instead of dying with SIGILL. No -march=native anywhere.
//
// The samples of a runner share its problem's scheme, Δt, horizon, reference, options, whether
// the sensors are noisy and the actuators' delay (a batch mixing them cannot be expressed: one
// runner per family, batch/engine.hpp). They differ by their initial state and, optionally,
// their gains, plant, vehicle, disturbances, sensor noise and actuator limits (run_problems).

#include <memory>
#include <string>
#include <vector>

#include "src/rollout.hpp"

namespace ftstune::batch {

enum class Isa { sse2, avx2, avx512 };
enum class BatchMath {
  exact,  // the core's pow and angle on all lanes, libm per lane for sin/cos, so3_log's atan2: bitwise the scalar
  fast    // xsimd's vectorised pow/sin/cos/atan2: a few ulp per call, trajectories drift
};
const char* to_string(Isa i);
const char* to_string(BatchMath m);

struct BatchOptions {
  BatchMath math = BatchMath::exact;
  bool reuse_predictions = true;  // as rollout(..., reuse_predictions)
  bool record_V_ct = true;        // as ClosedLoopModel::record_V_ct (false: V_ct = 0 in the rows)
  // Which kernel: empty = the best this CPU supports (or $FTSTUNE_SIMD_ISA if set);
  // "sse2", "avx2", "avx512" force one (refused if the CPU or the build lacks it).
  std::string isa;
};

/// Why `p` cannot fly in a lane of a runner made for `runner` (empty: it can): another time
/// grid, reference, [options], sensing or actuator delay than the runner's problem.
std::string lane_family_mismatch(const Problem& runner, const Problem& p);
/// lane_family_mismatch(a, b).empty(), without building a text.
bool same_lane_family(const Problem& a, const Problem& b);

/// The kernel side of a runner (one ISA, one math mode).
class LaneKernel {
 public:
  virtual ~LaneKernel() = default;
  virtual void run(const RigidBodyState<double>* x0, const DiscreteGains* gains, int count, RolloutEnd* ends) = 0;
  virtual void run_problems(const Problem* const* problems, int count, RolloutEnd* ends) = 0;
  virtual void copy_rows(int lane, long first, long n, StepRecord<double>* out) const = 0;
  virtual void copy_all_rows(long first, long n, StepRecord<double>* const* out) const = 0;
};

/// W rollouts in lock-step for one problem and scheme. The workspace (steps + 1 rows of W lanes,
/// structure of arrays) is allocated once, by make_batch_runner; run() allocates nothing but the
/// status messages of lanes that failed.
class BatchRunner {
 public:
  BatchRunner(std::unique_ptr<LaneKernel> k, Isa isa, int lanes, const Problem& pb, Scheme scheme, BatchMath math);
  ~BatchRunner();
  Isa isa() const { return isa_; }
  int lanes() const { return lanes_; }
  long steps() const { return steps_; }
  BatchMath math() const { return math_; }

  /// Runs `count` (1..lanes()) samples: x0[i] and gains[i] (gains == nullptr: the problem's
  /// discrete gains for all). results[i] is what rollout() returns for sample i (status,
  /// message, step, rows, state_rows). Unused lanes run a copy of sample 0 and are ignored.
  void run(const RigidBodyState<double>* x0, const DiscreteGains* gains, int count, RolloutResult* results);
  /// run, then every lane's valid rows into rows[i], as run_problems_into.
  void run_into(const RigidBodyState<double>* x0, const DiscreteGains* gains, int count, RolloutResult* results,
                StepRecord<double>* const* rows);

  /// Runs `count` (1..lanes()) problems of the runner's family, one per lane: lane i flies
  /// problems[i]'s initial state, plant, vehicle ([vehicle] m, J, actuator limits and lag),
  /// discrete and continuous gains, disturbances and sensor noise, each bitwise as
  /// rollout(*problems[i], scheme) would. What the lanes share is the runner's: Δt, horizon,
  /// reference, options, sensing on or off, the actuators' delay; a problem that differs there
  /// (lane_family_mismatch) is refused (std::logic_error: a caller groups runs by family, batch/engine.hpp).
  void run_problems(const Problem* const* problems, int count, RolloutResult* results);
  /// run_problems, then every lane's valid rows into rows[i] (lanes() pointers: lanes past
  /// `count` too, each rows[i] with room for steps() + 1 rows) by copy_all_rows.
  void run_problems_into(const Problem* const* problems, int count, RolloutResult* results,
                         StepRecord<double>* const* rows);

  /// Rows [first, first + n) of lane `lane` of the last run, as the scalar rollout writes them
  /// (valid for rows < results[lane].state_rows).
  void copy_rows(int lane, long first, long n, StepRecord<double>* out) const;
  /// Rows [first, first + n) of every lane at once, lane i into out[i] (lanes() pointers): each
  /// lane row is read once, where lanes() calls of copy_rows read the workspace lanes() times.
  void copy_all_rows(long first, long n, StepRecord<double>* const* out) const;

 private:
  void copy_valid_rows(int count, const RolloutResult* results, StepRecord<double>* const* rows) const;

  std::unique_ptr<LaneKernel> k_;
  Isa isa_;
  int lanes_;
  long steps_;
  Scheme scheme_;
  BatchMath math_;
  Problem pb_;  // the family: lane_family_mismatch against it
  std::vector<RolloutEnd> ends_;
  void results_from_ends(int count, RolloutResult* results) const;
};

/// Lane workspaces (steps + 1 rows of W lanes) above this stop paying: measured break-even
/// ~2000 steps at W = 8 (memory-bound beyond; docs/speed.md).
inline constexpr double kMaxLaneWorkspaceBytes = 8e6;
/// Whether `steps` steps in `lanes` lanes stay within kMaxLaneWorkspaceBytes (and lanes > 1).
inline bool lanes_pay(long steps, int lanes) {
  return lanes > 1 && static_cast<double>(lanes) * static_cast<double>(steps + 1) * sizeof(StepRecord<double>) <=
                          kMaxLaneWorkspaceBytes;
}

/// The kernel make_batch_runner(…, opt) would use: this CPU's widest, or the one opt.isa or
/// $FTSTUNE_SIMD_ISA names (lanes 0: no kernel of this build runs on this CPU). Throws
/// UsageError naming the option or the variable when it names no kernel this build
/// has and this CPU runs.
struct KernelChoice {
  Isa isa = Isa::sse2;
  int lanes = 0;
};
KernelChoice lane_kernel(const BatchOptions& opt = {});
/// lane_kernel(opt).lanes.
int lane_width(const BatchOptions& opt = {});

/// The runner for this CPU (or the kernel `opt.isa` or $FTSTUNE_SIMD_ISA names). Throws
/// UsageError when the named ISA is unknown, not built or not supported by this CPU;
/// std::runtime_error when no kernel runs here.
std::unique_ptr<BatchRunner> make_batch_runner(const Problem& pb, Scheme scheme, const BatchOptions& opt = {});

/// The ISAs this build has kernels for and this CPU can run, best last.
std::vector<Isa> available_isas();

/// The kernel libraries' entry points (one per ISA).
struct KernelEntry {
  Isa isa;
  int lanes;
  std::unique_ptr<LaneKernel> (*make)(const Problem&, Scheme, BatchMath, bool reuse, bool record_V_ct);
  /// out[i] = x[i]^y[i] by the exact lanes' pow (src/pow_core.hpp), W at a time (tests).
  void (*pow)(const double* x, const double* y, double* out, long n);
  /// out[i] = atan2(s[i], c[i]) (s[i] >= 0) by the lanes' angle (src/angle_core.hpp), W at a time (tests).
  void (*angle)(const double* s, const double* c, double* out, long n);
};

/// The exact lanes' pow of kernel `isa` (which must be built and run on this CPU) over n values.
void lane_pow(Isa isa, const double* x, const double* y, double* out, long n);
/// The lanes' atan2(s, c) for s >= 0 of kernel `isa` over n values.
void lane_angle(Isa isa, const double* s, const double* c, double* out, long n);

}  // namespace ftstune::batch
