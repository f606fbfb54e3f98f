// Explicit instantiation of the double rollout: callers include rollout.hpp but
// compile the loop once, here.
#include "rollout.hpp"

namespace ftstune {
template RolloutResult rollout<double>(const Problem&, Scheme, const PlantT<double>&,
                                       const DiscreteGainsT<double>&, const ContinuousGainsT<double>&,
                                       const RigidBodyState<double>&, RolloutWorkspace<double>&, bool);
}  // namespace ftstune
