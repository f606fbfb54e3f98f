// The Python module ftstune: the toolkit over the same libraries as the command line
// (ftstune::core, tuning, verify and the app library's command results, cli/results.hpp).
// Problems keep their text and overrides, so every change goes through the loader's
// validation exactly like `--set`; results are the commands' JSON as Python objects;
// trajectories are numpy arrays that own their memory. Long calls release the GIL.
// One file per area (Pinocchio's expose-*.cpp): expose_problem.cpp (the Problem type and the
// conversions every part uses), expose_simulate.cpp, expose_study.cpp, expose_tune.cpp,
// expose_campaign.cpp; python/module.hpp is what they share.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <csignal>
#include <exception>

#include "ftstune_version.hpp"
#include "python/module.hpp"
#include "src/thread_pool.hpp"

using namespace ftstune;
using namespace ftstune::python;

namespace ftstune::python {

namespace {
int long_call_depth = 0;  // guarded by the GIL: constructed and destroyed with it held
std::atomic<int> caught{0};  // the signal LongCall's handler took (not a callback's stop)
void on_signal(int sig) {
  caught.store(sig);
  interrupt_signal().store(sig);
}
}  // namespace

struct LongCall::Handlers {
  struct sigaction int_, term_;
};

LongCall::LongCall() {
  if (long_call_depth++ == 0) {
    saved_ = std::make_unique<Handlers>();
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &saved_->int_);
    sigaction(SIGTERM, &sa, &saved_->term_);
  }
  nogil_ = std::make_unique<py::gil_scoped_release>();
}

LongCall::~LongCall() {
  nogil_.reset();  // the GIL again
  if (--long_call_depth == 0 && saved_) {
    sigaction(SIGINT, &saved_->int_, nullptr);
    sigaction(SIGTERM, &saved_->term_, nullptr);
    // a signal the computation did not see (it ended first) is Python's again; one it saw
    // is raised as KeyboardInterrupt by the exception translator
    if (const int sig = caught.exchange(0); sig != 0) {
      interrupt_signal().store(0);
      if (std::uncaught_exceptions() == 0) PyErr_SetInterruptEx(sig);
    }
  }
}

}  // namespace ftstune::python

PYBIND11_MODULE(ftstune, m) {
  m.doc() =
      "ftstune: tune and verify discrete-time finite-time-stable tracking controllers on SE(3).\n\n"
      "The same C++ library as the ftstune command line, with numpy arrays in and out:\n"
      "  p = ftstune.load('problems/paper-helix.toml', set={'discrete.kl': 0.5})\n"
      "  tr = ftstune.simulate(p)            # tr.b (N+1, 3), tr.R (N+1, 3, 3), tr.summary (dict)\n"
      "Each command's function returns the content of its JSON output as Python objects.\n"
      "Bad input raises ValueError with the command line's message (naming the key); a failed\n"
      "optimisation raises ftstune.SolverError; a diverged rollout is a Trajectory whose\n"
      "summary['status'] says so.";
  m.attr("__version__") = FTSTUNE_VERSION;
  solver_error = PyErr_NewExceptionWithDoc("ftstune.SolverError",
                                           "An optimiser failed (no usable result): the message is the solver's.",
                                           PyExc_RuntimeError, nullptr);
  m.attr("SolverError") = py::handle(solver_error);

  py::register_exception_translator([](std::exception_ptr ep) {
    try {
      if (ep) std::rethrow_exception(ep);
    } catch (const MissingFileError& e) {  // a problem file that does not exist
      PyErr_SetString(PyExc_FileNotFoundError, e.what());
    } catch (const InputError& e) {  // ProblemError, UsageError: bad input (src/errors.hpp)
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const Interrupted& e) {
      PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    }
  });

  expose_problem(m);
  expose_simulate(m);
  expose_study(m);
  expose_tune(m);
  expose_campaign(m);
  expose_controller(m);
  m.def("max_threads", &max_threads, "The most threads any call may ask for (4 x the cores).");
}
