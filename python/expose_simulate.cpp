// ftstune.simulate, ftstune.simulate_batch (through the rollout engine, batch/engine.hpp), the
// Trajectory and Batch types, and the bare-rollout baseline of the overhead benchmark.
#include <cstdio>
#include <chrono>

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "batch/engine.hpp"
#include "cli/command.hpp"
#include "python/arrays.hpp"
#include "python/module.hpp"
#include "src/problem_io.hpp"
#include "src/thread_pool.hpp"

namespace ftstune::python {

namespace {

/// A run's arrays and summary (what `ftstune simulate` writes), independent of the problem.
/// The arrays are views into the run's rows, which live while the trajectory or any of its
/// arrays does and then go back to the problem's cache (the next simulate reuses the prepared
/// workspace). The run summary (noise floors and increments, src/run_summary.hpp) and its
/// dict are made from the rows when summary is first read.
struct Trajectory {
  py::dict arrays;
  std::shared_ptr<const ProblemFile> problem;  // the snapshot it ran
  std::shared_ptr<RecordCache> record;         // its record
  long rows = 0;
  std::shared_ptr<SimulationRun> run;          // the rows the arrays view

  py::object summary() const {
    if (!summary_dict) {
      {
        LongCall nogil;  // the GIL released, Ctrl-C seen by the computation
        std::lock_guard<std::mutex> l(*m);
        if (!json) {
          summarize_simulation(problem->problem, *run, false);
          json = std::make_unique<nlohmann::json>(std::move(run->json));
          json->update(*record->get(problem->problem));  // as run_simulation(..., with_record = true)
        }
      }
      if (!summary_dict) summary_dict = to_py(*json);
    }
    return summary_dict;
  }
  std::string status() const { return summary()["status"].cast<std::string>(); }

  mutable std::unique_ptr<nlohmann::json> json;  // summary.json
  mutable py::object summary_dict;
  std::unique_ptr<std::mutex> m = std::make_unique<std::mutex>();
};

/// The problem with its reference replaced by `reference` (simulate's argument): a callable
/// t -> (x, y, z) or (x, y, z, yaw) sampled at every step t_k = k dt, or a tuple (t, b_d) or
/// (t, b_d, yaw) of arrays; the min-snap spline through the points (trajectory = "waypoints",
/// with the yaw as a CSV's yaw column).
std::shared_ptr<const ProblemFile> with_reference(const PyProblem& p, const py::object& reference) {
  auto pf = std::make_shared<ProblemFile>(*p.pf);
  Reference& r = pf->problem.scenario.reference;
  std::vector<double> times, yaws;
  std::vector<Vec3d> points;
  auto finite_or_throw = [](double x, const std::string& what) {
    if (!std::isfinite(x)) throw UsageError("reference: " + what + " is not finite");
  };
  const bool callable = PyCallable_Check(reference.ptr());
  if (callable) {
    const Problem& pb = pf->problem;
    const char* shape = "reference(t) must return (x, y, z) or (x, y, z, yaw) of real numbers";
    for (long k = 0; k <= pb.steps() + 4; ++k) {  // the rollout looks up to 4 steps past T
      const double t = k * pb.scenario.dt;
      const py::object out = reference(t);
      if (!py::isinstance<py::sequence>(out) || py::isinstance<py::str>(out)) throw UsageError(shape);
      const py::sequence seq = out.cast<py::sequence>();
      if (seq.size() != 3 && seq.size() != 4) throw UsageError(shape);
      if (k > 0 && (seq.size() == 4) != !yaws.empty())
        throw UsageError("reference(t): the yaw is given at some times and not at others");
      char at[64];
      std::snprintf(at, sizeof at, "reference(%.17g)", t);
      double x[4];
      for (size_t i = 0; i < seq.size(); ++i) {
        const py::object item = seq[i];
        if (!py::isinstance<py::float_>(item) && !py::isinstance<py::int_>(item) &&
            !py::hasattr(item, "__float__"))
          throw UsageError(shape);
        if (PyComplex_Check(item.ptr())) throw UsageError(shape);
        try {
          x[i] = item.cast<double>();
        } catch (const py::cast_error&) {
          throw UsageError(shape);
        }
        finite_or_throw(x[i], std::string(at) + (i == 3 ? "'s yaw" : ""));
      }
      const Vec3d b(x[0], x[1], x[2]);
      if (seq.size() == 4) yaws.push_back(x[3]);
      times.push_back(t);
      points.push_back(b);
    }
  } else {
    const py::tuple tup = py::isinstance<py::tuple>(reference) || py::isinstance<py::list>(reference)
                              ? py::tuple(reference)
                              : py::tuple();
    if (tup.size() != 2 && tup.size() != 3)
      throw UsageError("reference: a callable t -> (x, y, z[, yaw]) or a tuple (t, b_d[, yaw]) of arrays");
    using Arr = py::array_t<double, py::array::c_style | py::array::forcecast>;
    const Arr T = Arr::ensure(tup[0]), B = Arr::ensure(tup[1]);
    if (!T || T.ndim() != 1) throw UsageError("reference: t must be an array of shape (N,)");
    const long N = static_cast<long>(T.shape(0));
    if (!B || B.ndim() != 2 || B.shape(0) != N || B.shape(1) != 3)
      throw UsageError("reference: b_d must be an array of shape (N, 3) with N = len(t) = " + std::to_string(N));
    Arr Y;
    const bool with_yaw = tup.size() == 3;
    if (with_yaw) {
      Y = Arr::ensure(tup[2]);
      if (!Y || Y.ndim() != 1 || Y.shape(0) != N) throw UsageError("reference: yaw must be an array of shape (N,)");
    }
    for (long i = 0; i < N; ++i) {
      times.push_back(T.at(i));
      finite_or_throw(times.back(), "t[" + std::to_string(i) + "]");
      points.emplace_back(B.at(i, 0), B.at(i, 1), B.at(i, 2));
      for (int d = 0; d < 3; ++d) finite_or_throw(points.back()(d), "b_d[" + std::to_string(i) + "]");
      if (with_yaw) {
        yaws.push_back(Y.at(i));
        finite_or_throw(yaws.back(), "yaw[" + std::to_string(i) + "]");
      }
    }
    if (N < 2) throw UsageError("reference: needs at least 2 points (got " + std::to_string(N) + ")");
    if (times.front() != 0.0) throw UsageError("reference: t[0] must be 0 (got " + std::to_string(times.front()) + ")");
    for (long i = 1; i < N; ++i)
      if (!(times[i] > times[i - 1])) throw UsageError("reference: t must increase strictly (t[" + std::to_string(i) + "])");
  }
  if (!yaws.empty() && (r.yaw || r.yaw_rate))
    throw UsageError("reference: gives a yaw and the problem's trajectory.yaw or yaw_rate is set: give one");
  if (!yaws.empty() && !(pf->problem.options.heading == Vec3d(1, 0, 0)))
    throw UsageError("reference: gives a yaw and the problem sets options.heading: give one");
  r.kind = TrajectoryKind::waypoints;
  r.max_speed.reset();
  // a callable samples a path in motion: free (natural) ends; arrays are waypoints, at rest at both ends
  r.ends = callable ? MinSnapSpline::Ends::natural : MinSnapSpline::Ends::rest;
  r.times = std::move(times);
  r.waypoints = std::move(points);
  r.yaws = unwrap_angles(std::move(yaws));
  if (std::string e = r.build_path(); !e.empty()) throw UsageError("reference: " + e);
  return pf;
}

Trajectory simulate(const PyProblem& p, const std::string& scheme, const std::string& plant,
                    const std::optional<std::string>& mode, const py::object& reference) {
  Trajectory t;
  t.problem = p.pf;
  t.record = p.record;
  if (!reference.is_none()) {
    t.problem = with_reference(p, reference);
    t.record = std::make_shared<RecordCache>();
  }
  // the run goes back to the cache when its last holder (the trajectory, an array) is freed
  t.run = std::shared_ptr<SimulationRun>(p.cache->take().release(),
                                         [c = std::weak_ptr<SimulationCache>(p.cache)](SimulationRun* r) {
                                           std::unique_ptr<SimulationRun> u(r);
                                           if (const auto cache = c.lock()) cache->give(std::move(u));
                                         });
  {
    LongCall nogil;  // the GIL released, Ctrl-C seen by the computation
    run_rollout(t.problem->problem, scheme, plant, mode.value_or(""), *t.run);
  }
  t.rows = t.run->res.rows;
  const py::capsule keep(new std::shared_ptr<SimulationRun>(t.run),
                         [](void* q) { delete static_cast<std::shared_ptr<SimulationRun>*>(q); });
  t.arrays = view_arrays(t.run->ws.rows, t.rows, keep);
  return t;
}

/// simulate_batch: M initial states (any of b0, v0, R0, Omega0 given; the others the
/// problem's), each rolled out on the LGVI model on the thread pool.
struct Batch {
  py::dict arrays;
  py::list summaries;
  py::array_t<std::int64_t> rows;
  std::string engine;  // which rollout ran them
};

std::vector<Vec3d> vec3_states(const py::object& a, const char* name, long& M) {
  std::vector<Vec3d> out;
  if (a.is_none()) return out;
  const auto arr = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!arr || arr.ndim() != 2 || arr.shape(1) != 3)
    throw UsageError(std::string(name) + ": an array of shape (M, 3)");
  const long m = static_cast<long>(arr.shape(0));
  if (M >= 0 && m != M)
    throw UsageError(std::string(name) + ": " + std::to_string(m) + " states, others have " + std::to_string(M));
  M = m;
  for (long i = 0; i < m; ++i) {
    out.emplace_back(arr.at(i, 0), arr.at(i, 1), arr.at(i, 2));
    if (!out.back().allFinite())  // the file's rule for every number
      throw UsageError(std::string(name) + "[" + std::to_string(i) + "]: must be finite");
  }
  return out;
}

/// R0 of simulate_batch: M rotations (M as the other arrays' when given).
std::vector<Mat3d> rotation_states(const py::object& R0, long& M) {
  std::vector<Mat3d> Rs;
  if (R0.is_none()) return Rs;
  const auto arr = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(R0);
  if (!arr || arr.ndim() != 3 || arr.shape(1) != 3 || arr.shape(2) != 3) throw UsageError("R0: an array of shape (M, 3, 3)");
  const long m = static_cast<long>(arr.shape(0));
  if (M >= 0 && m != M) throw UsageError("R0: " + std::to_string(m) + " states, others have " + std::to_string(M));
  M = m;
  for (long i = 0; i < m; ++i) {
    Mat3d R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = arr.at(i, r, c);
    if (!R.allFinite()) throw UsageError("R0[" + std::to_string(i) + "]: must be finite");
    Rs.push_back(R);
  }
  return Rs;
}

/// The runs of simulate_batch: the problem with each initial state set through the scenario
/// schema's own keys (finite; R0 a rotation, projected), exactly as the file's would be.
std::vector<Problem> batch_runs(const Problem& pb, const py::object& b0, const py::object& R0, const py::object& Omega0,
                                const py::object& v0) {
  long M = -1;
  const std::vector<Vec3d> B = vec3_states(b0, "b0", M);
  const std::vector<Vec3d> W = vec3_states(Omega0, "Omega0", M);
  const std::vector<Vec3d> Vv = vec3_states(v0, "v0", M);
  const std::vector<Mat3d> Rs = rotation_states(R0, M);
  if (M < 0) throw UsageError("simulate_batch: give at least one of b0, R0, Omega0, v0");
  Problem tmp = pb;
  std::vector<Section> sections = problem_sections(tmp);
  Section* sc = nullptr;
  for (Section& s : sections)
    if (s.name == "scenario") sc = &s;
  auto key = [&](const char* n) -> Key& {
    for (Key& k : sc->keys)
      if (k.name == n) return k;
    throw std::logic_error(std::string("scenario has no key ") + n);
  };
  std::vector<Problem> runs;
  runs.reserve(static_cast<size_t>(M));
  for (long i = 0; i < M; ++i) {
    auto check = [&](const char* n, const KeyValue& v) {
      const std::string why = key(n).set(v);
      if (!why.empty()) throw UsageError(std::string(n) + "[" + std::to_string(i) + "]: " + why);
    };
    if (!B.empty()) check("b0", B[i]);
    if (!Vv.empty()) check("v0", Vv[i]);
    if (!W.empty()) check("Omega0", W[i]);
    if (!Rs.empty()) check("R0", Rs[i]);
    runs.push_back(tmp);
  }
  return runs;
}

/// Which rollout ran a batch (Batch.engine).
std::string engine_text(const batch::RolloutEngine& eng) {
  const batch::RolloutEngine::Plan& plan = eng.last();
  std::string t = plan.lane_groups > 0 ? std::string("batched rollout, ") + batch::to_string(eng.isa()) + ", " +
                                             std::to_string(eng.lanes()) + " lanes, " +
                                             batch::to_string(eng.options().batch.math) + " math"
                                       : std::string("scalar rollout");
  return t + " on " + std::to_string(plan.threads) + (plan.threads == 1 ? " thread" : " threads");
}

Batch simulate_batch(const PyProblem& p, const py::object& b0, const py::object& R0, const py::object& Omega0,
                     const py::object& v0, const std::string& scheme_name, long threads, bool simd) {
  const auto snap = p.pf;
  const Problem& pb = snap->problem;
  Scheme scheme;
  if (!from_string(scheme_name, scheme))
    throw UsageError("--scheme: must be one of " + choices_text<Scheme>() + " (got " + scheme_name + ")");
  const std::vector<Problem> runs = batch_runs(pb, b0, R0, Omega0, v0);
  const long M = static_cast<long>(runs.size());
  const long N1 = pb.steps() + 1;
  ArraySet set({static_cast<py::ssize_t>(M), static_cast<py::ssize_t>(N1)}, true);
  std::vector<RolloutResult> results(static_cast<size_t>(M));
  std::vector<RunSummary> summaries(static_cast<size_t>(M));
  Batch b;
  {
    LongCall nogil;  // the GIL released, Ctrl-C seen by the computation
    // through the rollout engine: SIMD lanes, each bitwise rollout(), unless simd=False or the
    // horizon is too long for them to pay
    std::vector<const Problem*> ptr;
    for (const Problem& r : runs) ptr.push_back(&r);
    batch::EngineOptions opt;
    opt.lanes = simd;
    opt.threads = std::max(1, std::min<int>(thread_count(threads), static_cast<int>(M)));
    batch::RolloutEngine eng(scheme, opt);
    eng.fly(ptr.data(), ptr.size(), [&](std::size_t i, const RolloutResult& res, const RolloutWorkspace<double>& ws) {
      results[i] = res;
      summaries[i] = summarize(pb, scheme, res, ws);
      set.fill(ws, res.rows, static_cast<py::ssize_t>(i * N1));
    });
    b.engine = engine_text(eng);
  }
  b.arrays = set.to_dict();
  b.rows = py::array_t<std::int64_t>(static_cast<py::ssize_t>(M));
  for (long i = 0; i < M; ++i) {
    b.rows.mutable_at(i) = results[i].rows;
    nlohmann::json j = run_json(summaries[i]);
    j["plant"] = "lgvi";
    b.summaries.append(to_py(j));
  }
  return b;
}

/// Seconds of each of `repeats` bare C++ rollouts (workspace prepared once, outside the
/// timing): the baseline of the Python overhead benchmark (python/bench_overhead.py).
std::vector<std::pair<double, double>> bench_rollout(const PyProblem& p, const std::string& scheme_name, int repeats) {
  Scheme scheme;
  if (!from_string(scheme_name, scheme)) throw UsageError("--scheme: must be one of " + choices_text<Scheme>());
  const auto snap = p.pf;
  const Problem& pb = snap->problem;
  LongCall nogil;  // the GIL released, Ctrl-C seen by the computation
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  std::vector<std::pair<double, double>> out;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const RolloutResult r = rollout(pb, scheme, ws);
    const auto t1 = std::chrono::steady_clock::now();
    const nlohmann::json j = run_json(summarize(pb, scheme, r, ws));
    const auto t2 = std::chrono::steady_clock::now();
    out.emplace_back(std::chrono::duration<double>(t1 - t0).count(), std::chrono::duration<double>(t2 - t0).count());
    if (j.empty()) break;  // keeps j used
  }
  return out;
}

}  // namespace

void expose_simulate(py::module_& m) {
  py::class_<Trajectory>(m, "Trajectory",
                         "One closed-loop run: every column group of trajectory.csv as a read-only numpy array\n"
                         "(a strided view into the run's rows, kept alive by the array: it outlives the\n"
                         "trajectory and the problem; np.array(a) copies), and summary, a dict equal to\n"
                         "summary.json. Rows: N + 1 (= problem.steps + 1) for a complete run; fewer when the\n"
                         "run failed (summary['status'] says why, summary['failure_step'] where).\n"
                         "Arrays (float64 unless noted; rows = len(t)):\n"
                         "  k (rows,) int64; t, f, V, V_pos, V_att, V_l, att_err, Phi, V_psi, V_morse, V_ct,\n"
                         "  f_applied (rows,); clipped (rows,) bool;\n"
                         "  b, v, b_d, v_d, Omega, Omega_d, omega, psi, l, phi, tau, tau_applied (rows, 3);\n"
                         "  R, R_d (rows, 3, 3) (R[k] @ e3 is the thrust axis at step k).")
      .def("__getattr__",
           [](const Trajectory& t, const std::string& name) -> py::object {
             if (t.arrays.contains(name)) return t.arrays[py::str(name)];
             throw py::attribute_error("Trajectory has no array '" + name + "'");
           })
      .def_property_readonly("summary", &Trajectory::summary, "summary.json as a dict (made when first read).")
      .def_property_readonly("arrays", [](const Trajectory& t) { return t.arrays; },
                             "Every array by name (a dict; the same objects as the attributes).")
      .def("__len__", [](const Trajectory& t) { return t.rows; }, "The number of rows.")
      .def("__dir__", [](const Trajectory& t) {
        py::list l;
        for (auto kv : t.arrays) l.append(kv.first);
        l.append("summary");
        l.append("arrays");
        return l;
      })
      .def("__repr__", [](const Trajectory& t) {
        return "<ftstune.Trajectory " + std::to_string(t.rows) + " rows, status " +
               t.status() + ">";
      });

  m.def("simulate", &simulate, py::arg("problem"), py::arg("scheme") = "discrete", py::arg("plant") = "lgvi",
        py::arg("mode") = py::none(), py::arg("reference") = py::none(),
        "One closed loop, as `ftstune simulate`: scheme 'discrete' (eqs 47, 80) or 'continuous'\n"
        "(eqs 90, 91, sampled); plant 'lgvi' (the discrete model, eq 15) or 'cvode' (SUNDIALS\n"
        "CVODE); mode (cvode only) 'sampled' or 'continuous', None: the problem's cvode.mode.\n"
        "The arrays equal trajectory.csv's columns to the last bit; summary equals summary.json.\n"
        "reference (optional) replaces the problem's trajectory: a callable t -> (x, y, z) or\n"
        "(x, y, z, yaw), sampled at every step t_k = k dt (to 4 steps past T) through the\n"
        "minimum-snap spline with natural ends (trajectory.ends = 'natural': a path in motion);\n"
        "or a tuple (t, b_d) or (t, b_d, yaw) of arrays (t[0] = 0, increasing; past t[-1] the\n"
        "last point holds) through the spline of trajectory = 'waypoints', at rest at both ends.\n"
        "The yaw is unwrapped.\n"
        "A diverged or non-finite run is returned (summary['status']), not raised. Releases the GIL.");

  py::class_<Batch>(m, "Batch",
                    "M closed loops from M initial states: the Trajectory arrays with a leading M axis\n"
                    "(t: (M, N+1), b: (M, N+1, 3), R: (M, N+1, 3, 3), ...), NaN (k: -1) after a failed run's\n"
                    "last row; rows (M,) int64 the valid rows of each run; summaries, a list of M dicts\n"
                    "(summary.json of each run without the problem record).")
      .def("__getattr__",
           [](const Batch& b, const std::string& name) -> py::object {
             if (b.arrays.contains(name)) return b.arrays[py::str(name)];
             throw py::attribute_error("Batch has no array '" + name + "'");
           })
      .def_property_readonly("summaries", [](const Batch& b) { return b.summaries; }, "One dict per run.")
      .def_property_readonly("rows", [](const Batch& b) { return b.rows; }, "Valid rows of each run (M,).")
      .def_property_readonly("arrays", [](const Batch& b) { return b.arrays; }, "Every array by name.")
      .def_property_readonly("engine", [](const Batch& b) { return b.engine; },
                             "Which rollout ran the batch: 'batched rollout, <isa>, <W> lanes, exact math on T threads'\n"
                             "or 'scalar rollout on T threads'.")
      .def("__len__", [](const Batch& b) { return py::len(b.summaries); }, "M.");

  m.def("simulate_batch", &simulate_batch, py::arg("problem"), py::arg("b0") = py::none(), py::arg("R0") = py::none(),
        py::arg("Omega0") = py::none(), py::arg("v0") = py::none(), py::arg("scheme") = "discrete",
        py::arg("threads") = 0, py::arg("simd") = true,
        "M closed loops on the LGVI model from M initial states: b0, Omega0, v0 arrays (M, 3),\n"
        "R0 (M, 3, 3); those not given are the problem's scenario values. Each state is checked\n"
        "by the scenario's rules (finite; R0 a rotation, projected onto SO(3) like the file's).\n"
        "Run i equals simulate() of the problem with those initial values, bit for bit. Runs on\n"
        "the thread pool (threads 0: all cores) with the GIL released: through the rollout engine,\n"
        "SIMD lanes (exact math, each lane bitwise the scalar rollout; either scheme, sensor noise\n"
        "and actuators included) unless simd is False or the horizon is too long for the lanes to\n"
        "pay, else the scalar rollout; Batch.engine says which.");

  m.def("_bench_rollout", &bench_rollout, py::arg("problem"), py::arg("scheme") = "discrete", py::arg("repeats") = 50,
        "[(rollout, rollout + summary)] seconds of each C++ rollout on a prepared workspace, alone and\n"
        "with the run summary and its JSON (no arrays): the baselines of python/bench_overhead.py.");
}

}  // namespace ftstune::python
