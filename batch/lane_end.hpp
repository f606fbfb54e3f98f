#pragma once
// How one lane of a batch rollout ended, in static texts (no allocation in the loop); the
// baseline side turns it into the RolloutResult the scalar rollout returns.

#include "src/status.hpp"

namespace ftstune::batch {

struct LaneEnd {
  bool stopped = false;
  StatusCode code = StatusCode::ok;
  const char* prefix = "";  // "initial state: ", "at the predicted step k+1: ", ...
  const char* msg = "";
  const char* suffix = "";  // " is not finite (overflow)"
  long step = -1, rows = 0, state_rows = 0;
  long reference_step = -1;  // the reference overflowed at this step (message names it)
};

}  // namespace ftstune::batch
