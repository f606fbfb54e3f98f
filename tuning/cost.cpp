#include "tuning/cost.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "batch/engine.hpp"
#include "src/run_summary.hpp"
#include "tuning/params.hpp"

namespace ftstune {

std::vector<Problem> tuning_scenarios(const Problem& pb, const TuneSpec& spec) {
  std::vector<Problem> out;
  if (spec.scenarios.empty()) {
    out.push_back(pb);
    return out;
  }
  for (const ScenarioOverride& s : spec.scenarios) {
    Problem p = pb.on_grid({s.dt, s.tf});
    if (s.b0) p.scenario.b0 = *s.b0;
    if (s.R0) p.scenario.R0 = *s.R0;
    if (s.v0) p.scenario.v0 = *s.v0;
    if (s.Omega0) p.scenario.Omega0 = *s.Omega0;
    if (s.seed) p.disturbance.force.seed = p.disturbance.torque.seed = *s.seed;
    if (s.vehicle_m) p.vehicle.m = *s.vehicle_m;
    if (s.vehicle_J) p.vehicle.J = *s.vehicle_J;
    if (s.vehicle_motor_tau) p.vehicle.actuators.motor_tau = *s.vehicle_motor_tau;
    if (s.vehicle_delay_steps) p.vehicle.actuators.delay_steps = static_cast<long>(*s.vehicle_delay_steps);
    out.push_back(p);
  }
  return out;
}

CostBreakdown rollout_cost(const ClosedLoopModel<double>& model, const CostWeights& w, const RolloutResult& res,
                           const RolloutWorkspace<double>& ws) {
  const Problem& pb = model.pb();
  CostBreakdown c;
  c.status = res.status.code;
  const long N = ws.steps;
  if (!res.ok() || res.rows < 1) {
    // graded: a rollout that fails later costs less, so an optimiser can climb out
    const double reached = N > 0 ? static_cast<double>(std::max<long>(res.step, 0)) / N : 0.0;
    c.terms[kPenalty] = w.divergence_penalty * (2.0 - reached);
    c.total = c.terms[kPenalty];
    return c;
  }
  const double dt = pb.scenario.dt;
  const double mg = pb.plant.m * pb.plant.g;
  const double fmax = w.thrust_max < 0 ? 2 * mg : w.thrust_max;
  double pos = 0, att = 0, eff = 0, act = 0;
  for (long k = 0; k + 1 < res.rows; ++k) {
    const StepRecord<double>& r = ws.rows[k];
    pos += (r.b - r.bd).squaredNorm() * dt;
    att += r.att_err * dt;
    eff += ((r.f - mg) * (r.f - mg) + r.tau.squaredNorm()) * dt;
    const double over = std::max(0.0, r.f - fmax), under = std::max(0.0, w.thrust_min - r.f);
    const double tau_over = std::max(0.0, r.tau.norm() - w.torque_max);
    act += (over * over + under * under + tau_over * tau_over) * dt;
  }
  const StepRecord<double>& last = ws.rows[res.rows - 1];
  const double term = (last.b - last.bd).squaredNorm() + last.att_err * last.att_err;
  const long settled = position_settled_from(ws, res.rows, w.settle_tol);
  const double settle = settled >= 0 ? ws.rows[settled].t : pb.scenario.tf;
  double lyap = 0;
  if (w.lyapunov > 0) {  // the floors only when the term counts (they cost a pass over the rows)
    const std::vector<LyapunovFloor> fl = noise_floors(model, ws, res.rows);
    for (long k = 0; k + 1 < res.rows; ++k) {
      const StepRecord<double>& r0 = ws.rows[k];
      const StepRecord<double>& r1 = ws.rows[k + 1];
      if (significant_increment(r0.V(), r1.V(), floor_V(r0, fl[k]), floor_V(r1, fl[k + 1]))) lyap += r1.V() - r0.V();
    }
  }
  c.terms[kPosition] = w.position * pos;
  c.terms[kAttitude] = w.attitude * att;
  c.terms[kEffort] = w.effort * eff;
  c.terms[kSettling] = w.settling * settle;
  c.terms[kTerminal] = w.terminal * term;
  c.terms[kActuator] = w.actuator * act;
  c.terms[kLyapunov] = w.lyapunov * lyap;
  c.total = 0;
  for (int i = 0; i < kPenalty; ++i) c.total += c.terms[i];
  if (!std::isfinite(c.total)) {
    c.terms.fill(0);
    c.terms[kPenalty] = c.total = 2 * w.divergence_penalty;
    c.status = StatusCode::diverged;
  }
  return c;
}

// ---- evaluator ------------------------------------------------------------------------

CostEvaluator::CostEvaluator(const Problem& pb, const TuneSpec& spec, int threads, bool lanes)
    : pb_(pb), spec_(spec), scenarios_(tuning_scenarios(pb, spec)), flown_(scenarios_) {
  batch::EngineOptions opt;
  opt.lanes = lanes;                // throws for a bad $FTSTUNE_SIMD_ISA
  opt.batch.record_V_ct = false;    // no cost term or summary of a discrete run reads it
  opt.threads = std::max(1, std::min<int>(threads, static_cast<int>(scenarios_.size())));
  engine_ = std::make_unique<batch::RolloutEngine>(spec_.scheme, opt);
  for (const Problem& p : flown_) runs_.push_back(&p);
  lane_groups_ = engine_->plan(runs_.data(), runs_.size()).lane_groups;
}

CostEvaluator::~CostEvaluator() = default;

int CostEvaluator::lane_groups() const { return lane_groups_; }

CostBreakdown CostEvaluator::evaluate(const std::vector<double>& u, std::vector<CostBreakdown>* per_scenario,
                                      std::vector<RunSummary>* summaries) {
  std::vector<CostBreakdown> costs(scenarios_.size());
  if (summaries) summaries->assign(scenarios_.size(), RunSummary{});
  // each scenario with the evaluated gains (the engine flies each bitwise as its rollout())
  for (std::size_t i = 0; i < scenarios_.size(); ++i)
    apply_parameters<double>(spec_.parameters, u.data(), scenarios_[i], flown_[i].discrete, flown_[i].continuous);
  engine_->fly(runs_.data(), runs_.size(), [&](std::size_t i, const RolloutResult& res, const RolloutWorkspace<double>& ws) {
    ClosedLoopModel<double> model = closed_loop_model(flown_[i], spec_.scheme);
    model.record_V_ct = false;
    costs[i] = rollout_cost(model, spec_.weights, res, ws);
    if (summaries) (*summaries)[i] = summarize(scenarios_[i], spec_.scheme, res, ws, spec_.weights.settle_tol);
  });
  CostBreakdown agg;
  if (spec_.worst_case) {
    agg = costs[0];
    for (const auto& c : costs)
      if (c.total > agg.total) agg = c;
  } else {
    for (const auto& c : costs) {
      for (int t = 0; t < kNumTerms; ++t) agg.terms[t] += c.terms[t] / costs.size();
      agg.total += c.total / costs.size();
      if (c.status != StatusCode::ok) agg.status = c.status;
    }
  }
  if (per_scenario) *per_scenario = costs;
  return agg;
}

}  // namespace ftstune
