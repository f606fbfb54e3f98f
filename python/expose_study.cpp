// ftstune.reproduce, verify, tolerance, certify and gap: the study commands' JSON as Python
// objects.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "cli/command.hpp"
#include "python/module.hpp"
#include "src/thread_pool.hpp"

namespace ftstune::python {

namespace {


py::object reproduce(const PyProblem& p, bool quiet) {
  const auto snap = p.pf;
  nlohmann::json j;
  {
    LongCall nogil;  // the GIL released, Ctrl-C seen by the computation
    j = study_json(run_study(snap->problem, quiet));
  }
  return with_record(std::move(j), snap->problem);
}

py::object verify(const PyProblem& p, bool cvode, bool quiet, int attitudes, std::int64_t seed, double s_max,
                  double psi_max, int threads) {
  const auto snap = p.pf;
  require_integer_in("--attitudes", attitudes, 0, 100000);
  require_integer_in("--seed", seed, 0, 9223372036854775807LL);
  require_integer_in("--threads", threads, 0, max_threads());
  VerifyRequest req;
  req.attitudes = attitudes;
  req.seed = seed;
  req.s_max = s_max;
  req.psi_max = psi_max;
  req.threads = threads;
  const AttitudeSampling sampling = attitude_sampling(req);
  nlohmann::json j;
  {
    LongCall nogil;  // the GIL released, Ctrl-C seen by the computation
    const std::vector<StudyRollout> study = run_study(snap->problem, true);
    j = verify_json(verify_study(study, cvode, quiet, &sampling), sampling);
  }
  return with_record(std::move(j), snap->problem);
}

py::object tolerance(const PyProblem& p, double s_max, double psi_max, int random_runs, int initial_conditions,
                     bool strict_S, std::int64_t seed, int threads) {
  const auto snap = p.pf;
  require_integer_in("--random-runs", random_runs, 1, 1000000);
  require_integer_in("--initial-conditions", initial_conditions, 1, 1000);
  require_integer_in("--seed", seed, 0, 9223372036854775807LL);
  require_integer_in("--threads", threads, 0, max_threads());
  ToleranceRequest req;
  req.s_max = s_max;
  req.psi_max = psi_max;
  req.random_runs = random_runs;
  req.initial_conditions = initial_conditions;
  req.strict_S = strict_S;
  req.seed = seed;
  req.threads = threads;
  const ToleranceSettings ts = tolerance_settings(req);
  nlohmann::json j;
  {
    LongCall nogil;  // the GIL released, Ctrl-C seen by the computation
    j = tolerance_json(measure_tolerance_study(snap->problem, ts), ts);
  }
  return with_record(std::move(j), snap->problem);
}

py::object certify_py(const PyProblem& p, int threads) {
  const auto snap = p.pf;
  require_integer_in("--threads", threads, 0, max_threads());
  if (!snap->certify)
    throw UsageError(snap->problem.source + ": no [certify] section (see problems/hover-attitude-certify.toml)");
  const int n = thread_count(threads);
  nlohmann::json j;
  {
    LongCall nogil;  // the GIL released, Ctrl-C seen by the computation
    j = certificate_json(*snap, run_certify(*snap, n), n);
  }
  return with_record(std::move(j), snap->problem, snap->tune ? &*snap->tune : nullptr);
}

py::object gap(const PyProblem& p) {
  const auto snap = p.pf;
  nlohmann::json runs;
  {
    LongCall nogil;  // the GIL released, Ctrl-C seen by the computation
    int failures = 0;
    runs = run_gap(snap->problem, {}, failures);
  }
  return with_record({{"runs", runs}}, snap->problem);
}

}  // namespace

void expose_study(py::module_& m) {
  m.def("reproduce", &reproduce, py::arg("problem"), py::arg("quiet") = true,
        "The paper's study, as `ftstune reproduce --json`: {'runs': [...], 'table1': path,\n"
        "'problem': record, 'versions': ...}. quiet=False prints progress on stderr. Releases the GIL.");
  m.def("verify", &verify, py::arg("problem"), py::arg("cvode") = true, py::arg("quiet") = true,
        py::arg("attitudes") = 64, py::arg("seed") = 1, py::arg("s_max") = 0.1, py::arg("psi_max") = 0.5,
        py::arg("threads") = 0,
        "Lyapunov increments (with their noise floors), Lemma 3.1's decrease rates, the paper's\n"
        "claims, convergence and verdicts per run, as `ftstune verify --json` ({'runs': [...],\n"
        "'problem': ..., 'versions': ...}); cvode=False is --no-cvode. attitudes Haar-uniform initial\n"
        "attitudes (seed) per LGVI case give each its 'convergence_over_SO3' into N (81) of s_max,\n"
        "psi_max (attitudes=0: none); threads 0: all cores. Releases the GIL.");
  m.def("tolerance", &tolerance, py::arg("problem"), py::arg("s_max"), py::arg("psi_max"), py::arg("random_runs") = 16,
        py::arg("initial_conditions") = 4, py::arg("strict_S") = false, py::arg("seed") = 1, py::arg("threads") = 0,
        "The disturbance bound of eq (82) for the neighbourhood N (81) against the tolerance the\n"
        "closed loop shows, on every (dt, T) of the study, as `ftstune tolerance --json`\n"
        "(bound_impulse, bound_torque, neighbourhood, empirical_torque per class, ratio, per_dt, ...,\n"
        "problem, versions). initial_conditions: how many a disturbance must be tolerated from;\n"
        "strict_S is --strict-S. Releases the GIL.");
  m.def("certify", &certify_py, py::arg("problem"), py::arg("threads") = 0,
        "Proves one-step Lyapunov decrease over the box of states of the problem's [certify]\n"
        "section by interval branch and bound, as `ftstune certify --json`: status, fractions,\n"
        "every leaf ('boxes', 'tree'), counterexamples, limits, samples, seconds, problem_toml,\n"
        "problem, versions. threads 0: all cores. Releases the GIL.");
  m.def("gap", &gap, py::arg("problem"),
        "The discretisation gap, as `ftstune gap --json`: each scheme on each (dt, T) of the study on\n"
        "the LGVI model and the CVODE plant (sampled-data), with their largest differences. A CVODE\n"
        "failure is a run whose cvode status says so (the command exits 1). Releases the GIL.");
}

}  // namespace ftstune::python
