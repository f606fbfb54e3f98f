#pragma once
// Closed-loop rollout on the discrete plant (15): a model (problem, scheme, plant, gains),
// an initial state and a prepared workspace in; the workspace's rows (every step's state,
// reference, errors, inputs and Lyapunov values) and a status out. The step itself is the
// kernel's (src/step_kernel.hpp), shared with the SIMD lanes and the CVODE plant. The loop
// allocates nothing.

#include "src/closed_loop.hpp"
#include "src/plant.hpp"
#include "src/problem.hpp"
#include "src/rollout_end.hpp"
#include "src/step_kernel.hpp"
#include "src/step_record.hpp"

namespace ftstune {

/// Runs the closed loop from x0 for model.steps steps, one rollout per lane of T, each lane's
/// end in `ends`; throws std::logic_error unless `ws` was prepared for the model's problem.
template <class T>
void rollout_lanes(const ClosedLoopModel<T>& model, const RigidBodyState<T>& x0, RolloutWorkspace<T>& ws,
                   bool reuse_predictions, RolloutEnds<T>& ends) {
  StepKernel<T> kernel(model, ws, reuse_predictions, ends);
  LgviPlant<T> plant{model};
  fly(kernel, x0, plant);
}

/// Runs the closed loop from x0 for model.steps steps; throws std::logic_error unless `ws`
/// was prepared for the model's problem. Rows 0..result.rows−1 of ws.rows are valid; row k
/// holds the state at step k and the inputs applied over [t_k, t_{k+1}) (the last row: what
/// the law commands at t_N). On a failure at step k (k < steps + 1), row k still holds the
/// state and reference at step k (begin_row), so the errors at the failure are known.
/// `reuse_predictions` (default) lets a step reuse the law evaluations its predecessor made
/// for it when the state matches bit for bit; false recomputes all (same result).
template <class T>
RolloutResult rollout(const ClosedLoopModel<T>& model, const RigidBodyState<T>& x0, RolloutWorkspace<T>& ws,
                      bool reuse_predictions = true) {
  RolloutEnds<T> ends;
  rollout_lanes(model, x0, ws, reuse_predictions, ends);
  return ends.end[0].result();
}

/// Convenience: the problem's own gains and initial state, in double.
inline RolloutResult rollout(const Problem& pb, Scheme scheme, RolloutWorkspace<double>& ws,
                             bool reuse_predictions = true) {
  return rollout<double>(closed_loop_model(pb, scheme), initial_state<double>(pb), ws, reuse_predictions);
}

extern template RolloutResult rollout<double>(const ClosedLoopModel<double>&, const RigidBodyState<double>&,
                                              RolloutWorkspace<double>&, bool);

}  // namespace ftstune
