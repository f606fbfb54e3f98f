// Explicit instantiation of the double rollout: callers include rollout.hpp but
// compile the loop once, here.
#include "src/rollout.hpp"

namespace ftstune {
template RolloutResult rollout<double>(const ClosedLoopModel<double>&, const RigidBodyState<double>&,
                                       RolloutWorkspace<double>&, bool);
}  // namespace ftstune
