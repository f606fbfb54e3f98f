// ftstune.tune and ftstune.falsify: the tuned problem and the worst cases as Problems.
#include <cmath>

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "cli/command.hpp"
#include "cli/output.hpp"
#include "python/module.hpp"
#include "src/problem_io.hpp"

namespace ftstune::python {

namespace {

py::object tune(const PyProblem& p, const std::optional<std::string>& optimizer, long max_evals, double time_limit,
                std::int64_t seed, int threads, int multistart, const std::optional<std::string>& local,
                const std::optional<std::string>& out, const py::object& progress) {
  const auto snap = p.pf;
  const ProblemFile& pf = *snap;
  if (!pf.tune) throw UsageError(pf.problem.source + ": no [tune] section: nothing to tune");
  if (max_evals < 1) throw UsageError("--max-evals: must be an integer >= 1 (got " + std::to_string(max_evals) + ")");
  if (!(time_limit > 0) || !std::isfinite(time_limit)) throw UsageError("--time-limit: must be a finite number > 0");
  if (seed < 0) throw UsageError("--seed: must be in [0, 2^63 - 1]");
  if (multistart < 1 || multistart > 1000) throw UsageError("--multistart: must be an integer in [1, 1000]");
  TuneRequest req;
  req.optimizer = optimizer.value_or("");
  req.local = local.value_or("");
  req.max_evals = max_evals;
  req.time_limit = time_limit;
  req.seed = seed;
  req.threads = threads;
  req.multistart = multistart;
  req = resolved(req, pf, false);
  CallbackGuard guard;
  std::function<void(long, double, double)> cb;
  if (!progress.is_none())
    cb = [&progress, &guard](long evals, double best, double secs) {
      py::gil_scoped_acquire gil;
      if (guard.error) return;
      try {
        progress(evals, best, secs);
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      } catch (py::error_already_set& e) {
        guard.fail(std::move(e));
      }
    };
  const TuneSettings ts = tune_settings(req, pf, cb);
  TuneResult r;
  try {
    LongCall nogil;  // the GIL released, Ctrl-C seen by the computation
    r = run_tune(pf.problem, *pf.tune, ts);
  } catch (const Interrupted&) {
    if (guard.error) throw *guard.error;
    throw;
  }
  if (guard.error) throw *guard.error;
  const std::string not_met = unmet_requirements(r.requirements);
  if (not_met.empty() && !tune_succeeded(r)) {
    PyErr_SetString(solver_error, ("tune: " + r.opt.termination + ": " + r.opt.status.message()).c_str());
    throw py::error_already_set();
  }
  const std::string toml = tuned_problem_toml(pf, r, req);
  if (out) write_text(*out, toml);
  nlohmann::json j = tune_json(r, *pf.tune, req);
  j.update(record_json(pf.problem, &*pf.tune));
  py::dict d = to_py(j).cast<py::dict>();
  PyProblem tuned;
  tuned.text = toml;
  tuned.name = pf.problem.source;
  tuned.reload();
  d["tuned"] = py::cast(std::move(tuned));
  d["tuned_toml"] = toml;
  nlohmann::json reqs = nlohmann::json::array();
  for (const RequirementCheck& c : r.requirements)
    reqs.push_back({{"name", c.name}, {"value", c.value}, {"bound", c.bound}, {"holds", c.holds}, {"binds", c.binds}});
  d["requirements"] = to_py(reqs);
  d["requirements_met"] = not_met.empty();
  return std::move(d);
}

py::dict case_dict(const FalsifyCase& c, const std::string& source) {
  py::dict d;
  d["objective"] = c.objective;
  d["status"] = c.status;
  py::array_t<double> x(static_cast<py::ssize_t>(c.x.size()));
  std::copy(c.x.begin(), c.x.end(), x.mutable_data());
  d["x"] = x;
  PyProblem q;
  q.text = problem_to_toml(c.problem);
  q.name = source;
  q.reload();
  d["problem"] = py::cast(std::move(q));
  return d;
}

py::object falsify_py(const PyProblem& p, const std::string& scheme, const std::string& objective,
                      const std::string& optimizer, long budget, std::int64_t seed,
                      const std::optional<std::vector<double>>& rotation_center, double rotation_max, double omega_max,
                      double position_max, double velocity_max, double torque_max, const std::optional<std::string>& out) {
  const auto snap = p.pf;
  const Problem& pb = snap->problem;
  FalsifyRequest req;
  req.scheme = scheme;
  req.objective = objective;
  req.optimizer = optimizer;
  require_integer_in("--budget", budget, 1, 1000000000);
  require_integer_in("--seed", seed, 0, 9223372036854775807LL);
  req.budget = budget;
  req.seed = seed;
  if (rotation_center) {
    if (rotation_center->size() != 3) throw UsageError("--rotation-center: 3 numbers");
    for (double x : *rotation_center)
      if (!std::isfinite(x)) throw UsageError("--rotation-center: must be finite numbers");
    req.rotation_center = *rotation_center;
  }
  require_at_least("--rotation-max", rotation_max, 0);
  require_at_least("--omega-max", omega_max, 0);
  require_at_least("--position-max", position_max, 0);
  require_at_least("--velocity-max", velocity_max, 0);
  require_at_least("--torque-max", torque_max, 0);
  req.rotation_max = rotation_max;
  req.omega_max = omega_max;
  req.position_max = position_max;
  req.velocity_max = velocity_max;
  req.torque_max = torque_max;
  const FalsifySettings fs = falsify_settings(req);
  FalsifyResult r;
  {
    LongCall nogil;  // the GIL released, Ctrl-C seen by the computation
    r = falsify(pb, fs);
  }
  const std::string toml = worst_case_toml(pb, r, req);
  if (out) write_text(*out, toml);
  py::dict d;
  d["search"] = case_dict(r.search, pb.source);
  d["random"] = case_dict(r.random, pb.source);
  d["search_evaluations"] = r.search_evaluations;
  d["random_evaluations"] = r.random_evaluations;
  py::array_t<double> best(static_cast<py::ssize_t>(r.search_best_so_far.size()));
  std::copy(r.search_best_so_far.begin(), r.search_best_so_far.end(), best.mutable_data());
  d["search_best_so_far"] = best;
  d["optimizer_status"] = r.optimizer_status;
  d["search_beat_random"] = r.search.objective > r.random.objective;
  d["worst_toml"] = toml;
  return std::move(d);
}

}  // namespace

void expose_tune(py::module_& m) {
  m.def("tune", &tune, py::arg("problem"), py::arg("optimizer") = py::none(), py::arg("max_evals") = 2000,
        py::arg("time_limit") = 300.0, py::arg("seed") = 1, py::arg("threads") = 0, py::arg("multistart") = 1,
        py::arg("local") = py::none(), py::arg("out") = py::none(), py::arg("progress") = py::none(),
        "Tunes the gains of the problem's [tune] section, as `ftstune tune`: the content of --json\n"
        "(optimizer, seed, status, evaluations, initial_cost, final_cost, history, problem,\n"
        "versions) plus 'tuned' (a Problem), 'tuned_toml' (the text --out writes, also written to\n"
        "out when given), 'requirements' and 'requirements_met'. progress(evaluations, best_cost,\n"
        "seconds) is called with the GIL held; an exception it raises (or Ctrl-C) stops the tuning\n"
        "and is raised here. A failed optimisation raises ftstune.SolverError. Releases the GIL.");
  m.def("falsify", &falsify_py, py::arg("problem"), py::arg("scheme") = "discrete", py::arg("objective") = "dV_max",
        py::arg("optimizer") = "nlopt:GN_CRS2_LM", py::arg("budget") = 400, py::arg("seed") = 1,
        py::arg("rotation_center") = py::none(), py::arg("rotation_max") = 3.14159265358979323846,
        py::arg("omega_max") = 1.0, py::arg("position_max") = 1.0, py::arg("velocity_max") = 0.5,
        py::arg("torque_max") = 0.0, py::arg("out") = py::none(),
        "Worst-case search over initial conditions (and a constant torque) against random sampling,\n"
        "as `ftstune falsify`: 'search' and 'random' (objective, status, x (numpy), problem: the\n"
        "Problem that replays it), evaluations, search_best_so_far (numpy), optimizer_status,\n"
        "search_beat_random, and 'worst_toml', the file --out writes (also written to out).\n"
        "Releases the GIL.");
}

}  // namespace ftstune::python
