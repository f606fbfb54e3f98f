// Run-time choice of the kernel library and the baseline side of a runner (compiled without
// any -m flag). A kernel is used only when the build has it and the CPU (and the OS, for the
// register state) supports its instructions: __builtin_cpu_supports checks both.

#include "batch/batch_rollout.hpp"
#include "src/errors.hpp"
#include "src/schema.hpp"  // shorten

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>


extern "C" {
#ifdef FTSTUNE_HAVE_KERNEL_SSE2
const ftstune::batch::KernelEntry* ftstune_batch_kernel_sse2();
#endif
#ifdef FTSTUNE_HAVE_KERNEL_AVX2
const ftstune::batch::KernelEntry* ftstune_batch_kernel_avx2();
#endif
#ifdef FTSTUNE_HAVE_KERNEL_AVX512
const ftstune::batch::KernelEntry* ftstune_batch_kernel_avx512();
#endif
}

namespace ftstune::batch {
namespace {

bool cpu_has(Isa isa) {
  __builtin_cpu_init();
  switch (isa) {
    case Isa::sse2: return __builtin_cpu_supports("sse2");
    case Isa::avx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case Isa::avx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
             __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }
  return false;
}

const KernelEntry* built(Isa isa) {
  switch (isa) {
#ifdef FTSTUNE_HAVE_KERNEL_SSE2
    case Isa::sse2: return ftstune_batch_kernel_sse2();
#endif
#ifdef FTSTUNE_HAVE_KERNEL_AVX2
    case Isa::avx2: return ftstune_batch_kernel_avx2();
#endif
#ifdef FTSTUNE_HAVE_KERNEL_AVX512
    case Isa::avx512: return ftstune_batch_kernel_avx512();
#endif
    default: return nullptr;
  }
}

const KernelEntry& kernel_for(const std::string& requested) {
  std::string name = requested, where = "BatchOptions::isa";
  if (name.empty())
    if (const char* env = std::getenv("FTSTUNE_SIMD_ISA")) name = env, where = "FTSTUNE_SIMD_ISA (environment)";
  if (name.empty()) {
    const std::vector<Isa> av = available_isas();
    if (av.empty()) throw std::runtime_error("no SIMD kernel of this build runs on this CPU");
    return *built(av.back());
  }
  Isa isa;
  if (name == "sse2") isa = Isa::sse2;
  else if (name == "avx2") isa = Isa::avx2;
  else if (name == "avx512") isa = Isa::avx512;
  else  // the name shortened: a 100 kB variable is not echoed whole
    throw UsageError(where + ": SIMD ISA '" + shorten(name, 40) +
                     "': expected sse2, avx2 or avx512");
  if (!built(isa))
    throw UsageError(where + ": SIMD kernel '" + name + "' is not part of this build (FTSTUNE_SIMD_KERNELS)");
  if (!cpu_has(isa)) throw UsageError(where + ": this CPU does not support the '" + name + "' SIMD kernel");
  return *built(isa);
}

}  // namespace

const char* to_string(Isa i) {
  switch (i) {
    case Isa::sse2: return "sse2";
    case Isa::avx2: return "avx2";
    case Isa::avx512: return "avx512";
  }
  return "?";
}
const char* to_string(BatchMath m) { return m == BatchMath::exact ? "exact" : "fast"; }

std::vector<Isa> available_isas() {
  std::vector<Isa> out;
  for (Isa i : {Isa::sse2, Isa::avx2, Isa::avx512})
    if (built(i) && cpu_has(i)) out.push_back(i);
  return out;
}

namespace {
/// The kernel of `isa` for a test hook; refused when this build or CPU lacks it.
const KernelEntry& tested_kernel(Isa isa, const char* what) {
  if (!built(isa) || !cpu_has(isa)) throw std::logic_error(std::string(what) + ": kernel " + to_string(isa) + " not available");
  return *built(isa);
}
}  // namespace

void lane_pow(Isa isa, const double* x, const double* y, double* out, long n) {
  tested_kernel(isa, "lane_pow").pow(x, y, out, n);
}

void lane_angle(Isa isa, const double* s, const double* c, double* out, long n) {
  tested_kernel(isa, "lane_angle").angle(s, c, out, n);
}

bool same_lane_family(const Problem& a, const Problem& b) {
  return a.scenario.dt == b.scenario.dt && a.scenario.tf == b.scenario.tf && a.steps() == b.steps() &&
         a.scenario.reference == b.scenario.reference && a.options == b.options &&
         a.sensor.enabled() == b.sensor.enabled() && a.vehicle.actuators.delay_steps == b.vehicle.actuators.delay_steps;
}

std::string lane_family_mismatch(const Problem& runner, const Problem& p) {
  if (same_lane_family(runner, p)) return {};
  if (!(p.scenario.dt == runner.scenario.dt) || !(p.scenario.tf == runner.scenario.tf) || p.steps() != runner.steps())
    return "another time grid (scenario.dt, scenario.tf) than the runner's";
  if (!(p.scenario.reference == runner.scenario.reference)) return "another reference ([trajectory]) than the runner's";
  if (p.options != runner.options) return "other [options] than the runner's";
  if (p.sensor.enabled() != runner.sensor.enabled())
    return std::string("sensor noise ([sensor]) ") + (p.sensor.enabled() ? "on" : "off") + " where the runner's is " +
           (runner.sensor.enabled() ? "on" : "off");
  if (p.vehicle.actuators.delay_steps != runner.vehicle.actuators.delay_steps)
    return "another actuator delay (vehicle.delay_steps) than the runner's";
  return {};
}

BatchRunner::BatchRunner(std::unique_ptr<LaneKernel> k, Isa isa, int lanes, const Problem& pb, Scheme scheme,
                         BatchMath math)
    : k_(std::move(k)),
      isa_(isa),
      lanes_(lanes),
      steps_(pb.steps()),
      scheme_(scheme),
      math_(math),
      pb_(pb),
      ends_(static_cast<size_t>(lanes)) {}
BatchRunner::~BatchRunner() = default;

void BatchRunner::run(const RigidBodyState<double>* x0, const DiscreteGains* gains, int count, RolloutResult* results) {
  if (count < 1 || count > lanes_) throw std::logic_error("BatchRunner::run: count must be in 1..lanes()");
  k_->run(x0, gains, count, ends_.data());
  results_from_ends(count, results);
}

void BatchRunner::run_problems(const Problem* const* problems, int count, RolloutResult* results) {
  if (count < 1 || count > lanes_) throw std::logic_error("BatchRunner::run_problems: count must be in 1..lanes()");
  for (int i = 0; i < count; ++i)
    if (!same_lane_family(pb_, *problems[i]))
      throw std::logic_error("BatchRunner::run_problems: problem " + std::to_string(i) + " has " +
                                  lane_family_mismatch(pb_, *problems[i]));
  k_->run_problems(problems, count, ends_.data());
  results_from_ends(count, results);
}

void BatchRunner::run_problems_into(const Problem* const* problems, int count, RolloutResult* results,
                                    StepRecord<double>* const* rows) {
  run_problems(problems, count, results);
  copy_valid_rows(count, results, rows);
}

void BatchRunner::run_into(const RigidBodyState<double>* x0, const DiscreteGains* gains, int count,
                           RolloutResult* results, StepRecord<double>* const* rows) {
  run(x0, gains, count, results);
  copy_valid_rows(count, results, rows);
}

void BatchRunner::copy_valid_rows(int count, const RolloutResult* results, StepRecord<double>* const* rows) const {
  long most = 0;
  for (int i = 0; i < count; ++i) most = std::max(most, results[i].state_rows);
  copy_all_rows(0, most, rows);  // each lane row read once
}

void BatchRunner::results_from_ends(int count, RolloutResult* results) const {
  for (int i = 0; i < count; ++i) results[i] = ends_[static_cast<size_t>(i)].result();
}

void BatchRunner::copy_rows(int lane, long first, long n, StepRecord<double>* out) const {
  if (lane < 0 || lane >= lanes_ || first < 0 || n < 0 || first + n > steps_ + 1)
    throw std::out_of_range("BatchRunner::copy_rows: lane or row range out of range");
  k_->copy_rows(lane, first, n, out);
}

KernelChoice lane_kernel(const BatchOptions& opt) {
  if (opt.isa.empty() && available_isas().empty() && !std::getenv("FTSTUNE_SIMD_ISA")) return {};
  const KernelEntry& k = kernel_for(opt.isa);
  return {k.isa, k.lanes};
}

int lane_width(const BatchOptions& opt) { return lane_kernel(opt).lanes; }

void BatchRunner::copy_all_rows(long first, long n, StepRecord<double>* const* out) const {
  if (first < 0 || n < 0 || first + n > steps_ + 1) throw std::out_of_range("BatchRunner::copy_all_rows: row range out of range");
  k_->copy_all_rows(first, n, out);
}

std::unique_ptr<BatchRunner> make_batch_runner(const Problem& pb, Scheme scheme, const BatchOptions& opt) {
  const KernelEntry& k = kernel_for(opt.isa);
  return std::make_unique<BatchRunner>(k.make(pb, scheme, opt.math, opt.reuse_predictions, opt.record_V_ct), k.isa, k.lanes, pb,
                                       scheme, opt.math);
}

}  // namespace ftstune::batch
