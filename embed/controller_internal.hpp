#pragma once
// The public controller (include/ftstune/controller.hpp) made from a problem already loaded:
// the Python module's ftstune.Controller(problem).
#include "include/ftstune/controller.hpp"
#include "src/problem.hpp"

namespace ftstune::embed {

/// A controller of pb's laws (a copy of pb) with pb's reference.
Controller controller_for(const ftstune::Problem& pb, Scheme scheme);

}  // namespace ftstune::embed
