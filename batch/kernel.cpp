// One ISA's kernel: compiled once per ISA (FTSTUNE_KERNEL_ISA_SSE2 | _AVX2 | _AVX512) with that
// ISA's -m flags, -ffp-contract=off and hidden visibility, into its own shared library that
// exports one symbol, ftstune_batch_kernel_<isa>. Every inline function and template this file
// instantiates (Eigen's, the core's, the standard library's) binds inside that library, so no
// AVX-512 copy of an inline function can be picked by the linker for the baseline code (the
// ODR hazard of mixing -m flags), and nothing here runs unless the dispatcher calls it on a CPU
// that has the ISA.

#include <stdexcept>

#include "batch/batch_rollout.hpp"
#include "batch/lane.hpp"
#include "src/rollout.hpp"

#if !defined(FTSTUNE_KERNEL_ISA_SSE2) && !defined(FTSTUNE_KERNEL_ISA_AVX2) && !defined(FTSTUNE_KERNEL_ISA_AVX512)
#error "define FTSTUNE_KERNEL_ISA_SSE2, _AVX2 or _AVX512"
#endif

namespace ftstune::batch {
namespace {

#if defined(FTSTUNE_KERNEL_ISA_AVX512)
using Arch = xsimd::avx512bw;
constexpr Isa kIsa = Isa::avx512;
#elif defined(FTSTUNE_KERNEL_ISA_AVX2)
using Arch = xsimd::fma3<xsimd::avx2>;
constexpr Isa kIsa = Isa::avx2;
#else
using Arch = xsimd::sse2;
constexpr Isa kIsa = Isa::sse2;
#endif

using BExact = simd::Batch<Arch, simd::MathMode::exact>;
using BFast = simd::Batch<Arch, simd::MathMode::fast>;

}  // namespace
}  // namespace ftstune::batch

FTSTUNE_EIGEN_MIRROR_PACKET(ftstune::batch::BExact)
FTSTUNE_EIGEN_MIRROR_PACKET(ftstune::batch::BFast)

namespace ftstune::batch {
namespace {

constexpr int W = BExact::lanes;


// Lane l of a lane-typed value takes a double's bits.
template <class B>
void set_lane(B& to, int l, double x) { to.set_lane(l, x); }
template <class B, int R, int C>
void set_lane(Eigen::Matrix<B, R, C>& to, int l, const Eigen::Matrix<double, R, C>& x) {
  for (Eigen::Index i = 0; i < to.size(); ++i) to(i).set_lane(l, x(i));
}
template <class B>
void set_lane(PlantT<B>& to, int l, const Plant& x) {
  set_lane(to.m, l, x.m);
  set_lane(to.g, l, x.g);
  set_lane(to.J, l, x.J);
}
template <class B>
void set_lane(DiscreteGainsT<B>& to, int l, const DiscreteGains& g) {
  set_lane(to.p, l, g.p);
  set_lane(to.P, l, g.P);
  set_lane(to.beta, l, g.beta);
  set_lane(to.kappa, l, g.kappa);
  set_lane(to.kl, l, g.kl);
  set_lane(to.Gamma, l, g.Gamma);
  set_lane(to.K, l, g.K);
  set_lane(to.kp, l, g.kp);
}
template <class B>
void set_lane(ContinuousGainsT<B>& to, int l, const ContinuousGains& g) {
  set_lane(to.p, l, g.p);
  set_lane(to.Pr, l, g.Pr);
  set_lane(to.kt, l, g.kt);
  set_lane(to.L, l, g.L);
  set_lane(to.kp, l, g.kp);
  set_lane(to.kr, l, g.kr);
  set_lane(to.K, l, g.K);
}
template <class B>
void set_lane(RigidBodyState<B>& to, int l, const RigidBodyState<double>& x) {
  set_lane(to.b, l, x.b);
  set_lane(to.v, l, x.v);
  set_lane(to.R, l, x.R);
  set_lane(to.Omega, l, x.Omega);
}

template <class B>
class Kernel final : public LaneKernel {
 public:
  Kernel(const Problem& pb, Scheme scheme, bool reuse, bool record_V_ct) : pb_(pb), reuse_(reuse) {
    {  // copy_all_rows' buffer holds every lane field of a row
      int fields = 0;
      const StepRecord<B> row;
      StepRecord<double> out;
      for_each_lane_field(row, out, [&](const B&, double&) { ++fields; });
      if (fields > kLaneFields) throw std::logic_error("batch kernel: StepRecord has more lane fields than kLaneFields");
    }
    // the model in double, then broadcast: J⁻¹ and the vehicle are the scalar rollout's bits
    const ClosedLoopModel<double> d = closed_loop_model(pb_, scheme);
    m_.problem = &pb_;
    m_.scheme = scheme;
    m_.plant = d.plant.cast<B>();
    m_.vehicle = d.vehicle.cast<B>();
    m_.discrete = d.discrete.cast<B>();
    m_.continuous = d.continuous.cast<B>();
    m_.dt = B(pb_.scenario.dt);
    m_.steps = d.steps;
    m_.J_inv = d.J_inv.cast<B>();
    m_.record_V_ct = record_V_ct;
    m_.lane_problem.fill(&pb_);
    base_ = m_;
    ws_.prepare(pb_);
  }

  void run(const RigidBodyState<double>* x0, const DiscreteGains* gains, int count, RolloutEnd* ends) override {
    m_ = base_;  // the problem's plant, vehicle, gains and disturbances in every lane (run_problems changes them)
    RigidBodyState<B> x;
    for (int l = 0; l < W; ++l) {
      const int s = l < count ? l : 0;
      set_lane(x, l, x0[s]);
      if (gains) set_lane(m_.discrete, l, gains[s]);
    }
    rollout_lanes<B>(m_, x, ws_, reuse_, out_);
    for (int l = 0; l < count; ++l) ends[l] = out_.end[static_cast<size_t>(l)];
  }

  void run_problems(const Problem* const* pbs, int count, RolloutEnd* ends) override {
    RigidBodyState<B> x;
    for (int l = 0; l < W; ++l) {
      const Problem& p = *pbs[l < count ? l : 0];
      const ClosedLoopModel<double> d = closed_loop_model(p, m_.scheme);  // J⁻¹: the scalar's bits
      set_lane(x, l, initial_state<double>(p));
      set_lane(m_.plant, l, d.plant);
      set_lane(m_.vehicle, l, d.vehicle);
      set_lane(m_.J_inv, l, d.J_inv);
      set_lane(m_.discrete, l, d.discrete);
      set_lane(m_.continuous, l, d.continuous);
      m_.lane_problem[static_cast<size_t>(l)] = &p;  // disturbances, sensor noise, actuator limits
    }
    m_.lanes_differ = true;
    rollout_lanes<B>(m_, x, ws_, reuse_, out_);
    for (int l = 0; l < count; ++l) ends[l] = out_.end[static_cast<size_t>(l)];
  }

  void copy_rows(int lane, long first, long n, StepRecord<double>* out) const override {
    for (long j = 0; j < n; ++j) copy_row(ws_.rows[static_cast<size_t>(first + j)], lane, out[j]);
  }

  /// Each lane-valued field of a row is stored once for all lanes (lane(i) stores it per call).
  void copy_all_rows(long first, long n, StepRecord<double>* const* out) const override {
    alignas(64) double buf[kLaneFields * W];
    StepRecord<double> unused;  // the first pass only reads the lanes
    for (long j = 0; j < n; ++j) {
      const StepRecord<B>& r = ws_.rows[static_cast<size_t>(first + j)];
      int f = 0;
      for_each_lane_field(r, unused, [&](const B& a, double&) { a.v.store_aligned(buf + W * f++); });
      const std::uint32_t clipped = r.clipped.bits();
      for (int lane = 0; lane < W; ++lane) {
        StepRecord<double>& o = out[lane][j];
        copy_shared(r, o);
        o.clipped = (clipped >> lane) & 1u;
        f = 0;
        for_each_lane_field(r, o, [&](const B&, double& x) { x = buf[W * f++ + lane]; });
      }
    }
  }

 private:
  static constexpr int kLaneFields = 64;  // ≥ the count for_each_lane_field visits (57)

  /// fn(lane value, the double row's field) for every lane-valued field of a row, in one order.
  template <class Fn>
  static void for_each_lane_field(const StepRecord<B>& r, StepRecord<double>& o, Fn&& fn) {
    auto v3 = [&](const Vec3<B>& a, Vec3d& x) { for (int i = 0; i < 3; ++i) fn(a(i), x(i)); };
    auto m3 = [&](const Mat3<B>& a, Mat3d& x) { for (int i = 0; i < 9; ++i) fn(a(i), x(i)); };
    v3(r.b, o.b);
    v3(r.v, o.v);
    m3(r.R, o.R);
    v3(r.Omega, o.Omega);
    v3(r.phi, o.phi);
    fn(r.f, o.f);
    v3(r.tau, o.tau);
    m3(r.Rd, o.Rd);
    v3(r.Omegad, o.Omegad);
    v3(r.omega, o.omega);
    v3(r.psi, o.psi);
    v3(r.l, o.l);
    fn(r.Phi, o.Phi);
    fn(r.V_pos, o.V_pos);
    fn(r.V_l, o.V_l);
    fn(r.V_psi, o.V_psi);
    fn(r.V_morse, o.V_morse);
    fn(r.V_ct, o.V_ct);
    fn(r.att_err, o.att_err);
    fn(r.f_applied, o.f_applied);
    v3(r.tau_applied, o.tau_applied);
  }
  /// The fields every lane shares (clipped is a mask: copied beside them).
  static void copy_shared(const StepRecord<B>& r, StepRecord<double>& o) {
    o.k = r.k;
    o.t = r.t;
    o.bd = r.bd;
    o.vd = r.vd;
  }
  static void copy_row(const StepRecord<B>& r, int lane, StepRecord<double>& o) {
    copy_shared(r, o);
    o.clipped = r.clipped.lane(lane);
    for_each_lane_field(r, o, [lane](const B& a, double& x) { x = a.lane(lane); });
  }

  Problem pb_;
  bool reuse_;
  ClosedLoopModel<B> m_, base_;
  RolloutWorkspace<B> ws_;
  RolloutEnds<B> out_;
};

/// out[i] = f(x[i], y[i]) for n values, W lanes at a time (a ragged tail padded with 1).
template <class F>
void over_lanes(const double* x, const double* y, double* out, long n, F f) {
  alignas(64) double a[W], b[W], r[W];
  for (long i = 0; i < n; i += W) {
    const long m = std::min<long>(W, n - i);
    for (int l = 0; l < W; ++l) a[l] = l < m ? x[i + l] : 1.0, b[l] = l < m ? y[i + l] : 1.0;
    f(BExact::load(a), BExact::load(b)).store(r);
    for (long l = 0; l < m; ++l) out[i + l] = r[l];
  }
}

void pow_lanes(const double* x, const double* y, double* out, long n) {
  over_lanes(x, y, out, n, [](const BExact& a, const BExact& b) { return pow(a, b); });
}

void angle_lanes(const double* s, const double* c, double* out, long n) {
  over_lanes(s, c, out, n, [](const BExact& a, const BExact& b) { return powcore::angle_core<BExact>(a, b); });
}

std::unique_ptr<LaneKernel> make(const Problem& pb, Scheme scheme, BatchMath math, bool reuse, bool record_V_ct) {
  if (math == BatchMath::exact) return std::make_unique<Kernel<BExact>>(pb, scheme, reuse, record_V_ct);
  return std::make_unique<Kernel<BFast>>(pb, scheme, reuse, record_V_ct);
}

}  // namespace
}  // namespace ftstune::batch

#if defined(FTSTUNE_KERNEL_ISA_AVX512)
#define FTSTUNE_KERNEL_SYMBOL ftstune_batch_kernel_avx512
#elif defined(FTSTUNE_KERNEL_ISA_AVX2)
#define FTSTUNE_KERNEL_SYMBOL ftstune_batch_kernel_avx2
#else
#define FTSTUNE_KERNEL_SYMBOL ftstune_batch_kernel_sse2
#endif

extern "C" __attribute__((visibility("default"))) const ftstune::batch::KernelEntry* FTSTUNE_KERNEL_SYMBOL() {
  static const ftstune::batch::KernelEntry e{ftstune::batch::kIsa, ftstune::batch::W, &ftstune::batch::make, &ftstune::batch::pow_lanes,
                                               &ftstune::batch::angle_lanes};
  return &e;
}
