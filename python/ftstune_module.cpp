// The Python module ftstune: the toolkit over the same libraries as the command line
// (ftstune::core, tuning, verify and the app library's command results, cli/results.hpp).
// Problems keep their text and overrides, so every change goes through the loader's
// validation exactly like `--set`; results are the commands' JSON as Python objects;
// trajectories are numpy arrays that own their memory. Long calls release the GIL.
#include <charconv>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <type_traits>

#include "batch/engine.hpp"
#include "cli/campaign_run.hpp"
#include "cli/command.hpp"
#include "cli/outputs.hpp"
#include "cli/output.hpp"
#include "cli/figures.hpp"
#include "cli/results.hpp"
#include "ftstune_version.hpp"
#include "src/interrupt.hpp"
#include "src/problem_io.hpp"
#include "src/thread_pool.hpp"

namespace py = pybind11;
using namespace pybind11::literals;
using namespace ftstune;

namespace {

// ---------- errors ----------

/// ftstune.SolverError (set at module import).
PyObject* solver_error = nullptr;

// ---------- JSON -> Python ----------

/// A new reference to j as Python objects, through the C API (the summary of every simulate
/// is converted when read: no intermediate std::string or pybind11 handles).
PyObject* to_py_raw(const nlohmann::json& j) {
  using t = nlohmann::json::value_t;
  switch (j.type()) {
    case t::boolean: return PyBool_FromLong(j.get<bool>());
    case t::number_integer: return PyLong_FromLongLong(j.get<std::int64_t>());
    case t::number_unsigned: return PyLong_FromUnsignedLongLong(j.get<std::uint64_t>());
    case t::number_float: return PyFloat_FromDouble(j.get<double>());
    case t::string: {
      const std::string& s = j.get_ref<const std::string&>();
      return PyUnicode_FromStringAndSize(s.data(), static_cast<Py_ssize_t>(s.size()));
    }
    case t::array: {
      PyObject* l = PyList_New(static_cast<Py_ssize_t>(j.size()));
      if (!l) return nullptr;
      Py_ssize_t i = 0;
      for (const auto& x : j) {
        PyObject* v = to_py_raw(x);
        if (!v) {
          Py_DECREF(l);
          return nullptr;
        }
        PyList_SET_ITEM(l, i++, v);  // steals v
      }
      return l;
    }
    case t::object: {
      PyObject* d = PyDict_New();
      if (!d) return nullptr;
      for (auto it = j.begin(); it != j.end(); ++it) {
        const std::string& k = it.key();
        PyObject* key = PyUnicode_FromStringAndSize(k.data(), static_cast<Py_ssize_t>(k.size()));
        PyObject* v = key ? to_py_raw(it.value()) : nullptr;
        const int rc = v ? PyDict_SetItem(d, key, v) : -1;
        Py_XDECREF(key);
        Py_XDECREF(v);
        if (rc != 0) {
          Py_DECREF(d);
          return nullptr;
        }
      }
      return d;
    }
    default: Py_RETURN_NONE;  // null (and discarded)
  }
}
py::object to_py(const nlohmann::json& j) {
  PyObject* o = to_py_raw(j);
  if (!o) throw py::error_already_set();
  return py::reinterpret_steal<py::object>(o);
}

// ---------- Python value -> the text after "key=" of --set ----------

std::string number_text(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  std::string s(buf);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string value_text(const py::handle& v, const std::string& key) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();  // as the CLI: TOML, else a bare string
  if (py::isinstance<py::int_>(v)) return py::str(v).cast<std::string>();
  if (py::isinstance<py::float_>(v)) return number_text(v.cast<double>());
  py::module_ np = py::module_::import("numpy");
  if (py::isinstance(v, np.attr("ndarray"))) return value_text(v.attr("tolist")(), key);
  if (py::isinstance(v, np.attr("generic"))) return value_text(v.attr("item")(), key);
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    std::string s = "[";
    bool first = true;
    for (const py::handle& x : v) {
      s += (first ? "" : ", ") + value_text(x, key);
      first = false;
    }
    return s + "]";
  }
  throw py::type_error(key + ": a value of type " + py::str(v.get_type().attr("__name__")).cast<std::string>() +
                       " cannot be a problem value (bool, int, float, str or a list of them)");
}

std::vector<std::string> set_list(const py::object& set) {
  std::vector<std::string> out;
  if (set.is_none()) return out;
  if (!py::isinstance<py::dict>(set)) throw py::type_error("set: a dict {\"section.key\": value}");
  for (const auto& [k, v] : set.cast<py::dict>()) {
    const std::string key = py::str(k).cast<std::string>();
    out.push_back(key + "=" + value_text(v, key));
  }
  return out;
}

// ---------- Problem ----------

/// A problem file as the command line reads it: its text, its name and the overrides
/// applied, and the validated result.
/// Prepared runs of simulate on one problem, reused by its next calls (a workspace is
/// prepared once): a Trajectory holds its run until its summary is made (or it is freed),
/// then gives it back.
struct SimulationCache {
  std::mutex m;
  std::unique_ptr<SimulationRun> spare;
  std::unique_ptr<SimulationRun> take() {
    std::lock_guard<std::mutex> l(m);
    return spare ? std::move(spare) : std::make_unique<SimulationRun>();
  }
  void give(std::unique_ptr<SimulationRun> r) {
    std::lock_guard<std::mutex> l(m);
    if (!spare) spare = std::move(r);
  }
};

/// The problem record of a snapshot (record_json), made once for every trajectory of it.
struct RecordCache {
  std::mutex m;
  std::shared_ptr<const nlohmann::json> record;
  std::shared_ptr<const nlohmann::json> get(const Problem& pb) {
    std::lock_guard<std::mutex> l(m);
    if (!record) record = std::make_shared<const nlohmann::json>(record_json(pb));
    return record;
  }
};

struct PyProblem {
  std::string text, name;
  std::vector<std::string> sets;
  // an immutable snapshot: a call that released the GIL keeps its own reference, so set()
  // from another thread never changes a problem under a running computation
  std::shared_ptr<const ProblemFile> pf;
  std::shared_ptr<RecordCache> record = std::make_shared<RecordCache>();  // of pf
  std::shared_ptr<SimulationCache> cache = std::make_shared<SimulationCache>();

  PyProblem() = default;
  PyProblem(const PyProblem& o) : text(o.text), name(o.name), sets(o.sets), pf(o.pf), record(o.record) {}
  PyProblem& operator=(const PyProblem&) = delete;

  void reload() {
    pf = std::make_shared<const ProblemFile>(read_problem_file(ProblemDocument::parse(text, name, sets)));
    record = std::make_shared<RecordCache>();
  }
  void set(const std::string& key, const py::handle& value) {
    sets.push_back(key + "=" + value_text(value, key));
    try {
      reload();
    } catch (...) {
      sets.pop_back();
      throw;
    }
  }
  py::object get(const std::string& key) const {
    const nlohmann::json all = problem_file_json(*pf);
    const nlohmann::json* j = &all;
    std::string rest = key;
    while (true) {
      const auto dot = rest.find('.');
      const std::string part = rest.substr(0, dot);
      if (!j->is_object() || !j->contains(part)) throw UsageError(key + ": unknown key (see ftstune schema)");
      j = &(*j)[part];
      if (dot == std::string::npos) break;
      rest = rest.substr(dot + 1);
    }
    return to_py(*j);
  }
};

std::vector<std::string> with_grid(std::vector<std::string> sets, const std::optional<double>& dt,
                                   const std::optional<double>& tf) {
  if (dt) sets.push_back("scenario.dt=" + number_text(*dt));
  if (tf) sets.push_back("scenario.tf=" + number_text(*tf));
  return sets;
}

PyProblem load(const std::optional<std::string>& path_in, const py::object& set, std::optional<double> dt,
               std::optional<double> tf) {
  const std::string path = path_in ? *path_in : source_file("problems/paper-helix.toml");
  PyProblem p;
  p.sets = with_grid(set_list(set), dt, tf);
  p.pf = std::make_shared<const ProblemFile>(read_problem_file(ProblemDocument::load(path, p.sets)));  // the file's checks and the loader's
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  p.text = os.str();
  p.name = path;
  return p;
}

PyProblem loads(const std::string& text, const py::object& set, const std::string& name, std::optional<double> dt,
                std::optional<double> tf) {
  PyProblem p;
  p.text = text;
  p.name = name;
  p.sets = with_grid(set_list(set), dt, tf);
  p.reload();
  return p;
}

// ---------- arrays ----------

/// A new C-contiguous float64 / int64 / bool array of shape dims[0..nd), owning its memory
/// (uninitialised), made by numpy's C API directly (PyArray_NewFromDescr: no shape vectors).
template <class T>
constexpr int npy_type() {
  if constexpr (std::is_same_v<T, double>) return py::detail::npy_api::NPY_DOUBLE_;
  else if constexpr (std::is_same_v<T, bool>) return py::detail::npy_api::NPY_BOOL_;
  else if constexpr (std::is_same_v<T, std::uint64_t>) return py::detail::npy_api::NPY_UINT64_;
  else {
    static_assert(std::is_same_v<T, std::int64_t>, "float64, bool, int64 or uint64");
    return py::detail::npy_api::NPY_INT64_;
  }
}
template <class T>
py::array new_array(int nd, const Py_intptr_t* dims) {
  const auto& api = py::detail::npy_api::get();
  PyObject* a = api.PyArray_NewFromDescr_(api.PyArray_Type_, api.PyArray_DescrFromType_(npy_type<T>()), nd, dims,
                                          nullptr, nullptr, 0, nullptr);  // steals the descriptor
  if (!a) throw py::error_already_set();
  return py::reinterpret_steal<py::array>(a);
}
template <class T>
T* array_data(const py::array& a) {
  return reinterpret_cast<T*>(py::detail::array_proxy(a.ptr())->data);
}
void make_read_only(const py::array& a) { py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_; }

/// The float64 column groups of trajectory.csv: name and width (1, 3 or 9 = row-major 3x3),
/// in the order ArraySet::fill writes them.
struct Column {
  const char* name;
  int width;
};
template <class V>
void put3(const V& v, double* o) {
  o[0] = v(0), o[1] = v(1), o[2] = v(2);
}
void put9(const Mat3d& M, double* o) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) o[3 * i + j] = M(i, j);
}
const std::vector<Column>& columns() {
  static const std::vector<Column> c = {
      {"t", 1},
      {"b", 3},
      {"v", 3},
      {"b_d", 3},
      {"R", 9},
      {"Omega", 3},
      {"f", 1},
      {"tau", 3},
      {"V_pos", 1},
      {"V_att", 1},
      {"V_l", 1},
      {"att_err", 1},
      {"v_d", 3},
      {"phi", 3},
      {"R_d", 9},
      {"Omega_d", 3},
      {"omega", 3},
      {"psi", 3},
      {"l", 3},
      {"Phi", 1},
      {"V_psi", 1},
      {"V_morse", 1},
      {"V_ct", 1},
      {"V", 1},
      {"f_applied", 1},
      {"tau_applied", 3},
  };
  return c;
}

/// The arrays of one run or a batch: made with the GIL held, filled through raw pointers
/// (without it). `padded`: rows after a run's end are NaN (k = -1, clipped = False), written by
/// fill(), so every run must be filled once.
/// lead: the leading axes, (N+1,) or (M, N+1).
struct ArraySet {
  std::vector<py::array> arrays;  // in the order of columns()
  std::vector<double*> data;
  py::array k, clipped;
  std::int64_t* k_data = nullptr;
  bool* clipped_data = nullptr;

  py::ssize_t run_rows = 0;  // padded: rows per run (the last lead axis), the tail fill() pads

  ArraySet(std::initializer_list<py::ssize_t> lead, bool padded) {
    const int nl = static_cast<int>(lead.size());
    Py_intptr_t dims[4];
    std::copy(lead.begin(), lead.end(), dims);
    if (padded) run_rows = dims[nl - 1];
    arrays.reserve(columns().size());
    data.reserve(columns().size());
    for (const Column& c : columns()) {
      dims[nl] = dims[nl + 1] = 3;
      arrays.push_back(new_array<double>(nl + (c.width == 3 ? 1 : c.width == 9 ? 2 : 0), dims));
      data.push_back(array_data<double>(arrays.back()));
    }
    k = new_array<std::int64_t>(nl, dims);
    clipped = new_array<bool>(nl, dims);
    k_data = array_data<std::int64_t>(k);
    clipped_data = array_data<bool>(clipped);
  }
  /// Copies rows 0..rows−1 of ws to row offset `first` (run i of a batch: first = i (N+1)),
  /// one column at a time (in the order of columns(); sequential writes, faster than a row
  /// at a time into 28 arrays).
  void fill(const RolloutWorkspace<double>& ws, long rows, py::ssize_t first) {
    const StepRecord<double>* x = ws.rows.data();
    size_t c = 0;
    auto s1 = [&](auto get) {
      double* o = data[c++] + first;
      for (long r = 0; r < rows; ++r) o[r] = get(x[r]);
    };
    auto s3 = [&](auto get) {
      double* o = data[c++] + 3 * first;
      for (long r = 0; r < rows; ++r) put3(get(x[r]), o + 3 * r);
    };
    auto s9 = [&](auto get) {
      double* o = data[c++] + 9 * first;
      for (long r = 0; r < rows; ++r) put9(get(x[r]), o + 9 * r);
    };
    using S = StepRecord<double>;
#define FTS_F1(m) s1([](const S& y) { return y.m; })
#define FTS_F3(m) s3([](const S& y) -> const Vec3d& { return y.m; })
#define FTS_F9(m) s9([](const S& y) -> const Mat3d& { return y.m; })
    FTS_F1(t), FTS_F3(b), FTS_F3(v), FTS_F3(bd), FTS_F9(R), FTS_F3(Omega), FTS_F1(f), FTS_F3(tau), FTS_F1(V_pos),
        FTS_F1(V_att()), FTS_F1(V_l), FTS_F1(att_err), FTS_F3(vd), FTS_F3(phi), FTS_F9(Rd), FTS_F3(Omegad),
        FTS_F3(omega), FTS_F3(psi), FTS_F3(l), FTS_F1(Phi), FTS_F1(V_psi), FTS_F1(V_morse), FTS_F1(V_ct), FTS_F1(V()),
        FTS_F1(f_applied), FTS_F3(tau_applied);
#undef FTS_F1
#undef FTS_F3
#undef FTS_F9
    if (c != data.size()) throw std::logic_error("ArraySet::fill: the columns do not match columns()");
    for (long r = 0; r < rows; ++r) {
      k_data[first + r] = x[r].k;
      clipped_data[first + r] = x[r].clipped;
    }
    if (run_rows > rows) {  // the run's rows after its end (each run is filled once)
      const py::ssize_t end = first + run_rows;
      for (size_t i = 0; i < data.size(); ++i) {
        const int w = columns()[i].width;
        std::fill(data[i] + w * (first + rows), data[i] + w * end, std::nan(""));
      }
      std::fill(k_data + first + rows, k_data + end, -1);
      std::fill(clipped_data + first + rows, clipped_data + end, false);
    }
  }
  /// The arrays by name, read-only.
  py::dict to_dict() const {
    py::dict d;
    const auto& cols = columns();
    auto put = [&d](const char* name, const py::array& a) {
      make_read_only(a);
      d[py::str(name)] = a;
    };
    put("k", k);
    for (size_t c = 0; c < cols.size(); ++c) put(cols[c].name, arrays[c]);
    put("clipped", clipped);
    return d;
  }
};

/// A read-only view (no copy) of memory that `base` keeps alive: an array of nd dimensions
/// with the given byte strides, numpy's C API directly.
template <class T>
py::array view_array(int nd, Py_intptr_t* dims, Py_intptr_t* strides, const void* data, const py::object& base) {
  const auto& api = py::detail::npy_api::get();
  PyObject* a = api.PyArray_NewFromDescr_(api.PyArray_Type_, api.PyArray_DescrFromType_(npy_type<T>()), nd, dims,
                                          strides, const_cast<void*>(data), 0, nullptr);  // flags 0: read-only
  if (!a) throw py::error_already_set();
  py::array arr = py::reinterpret_steal<py::array>(a);
  if (api.PyArray_SetBaseObject_(a, base.inc_ref().ptr()) != 0) throw py::error_already_set();  // steals
  return arr;
}

/// The arrays of one run as views into its rows (StepRecord<double>, an array of structs:
/// row stride sizeof(StepRecord), a 3-vector's entries 8 bytes apart, a 3x3 matrix
/// column-major so R[k, i, j] = R_k(i, j) has strides (row, 8, 24)); V_att and V, sums the
/// rows do not store, are computed into arrays of their own. `keep` owns the rows.
py::dict view_arrays(const std::vector<StepRecord<double>>& x, long rows, const py::object& keep) {
  using S = StepRecord<double>;
  Py_intptr_t dims[3] = {static_cast<Py_intptr_t>(rows), 3, 3};
  Py_intptr_t st[3] = {static_cast<Py_intptr_t>(sizeof(S)), 8, 24};
  py::dict d;
  auto off = [](const auto& member) { return static_cast<const void*>(&member); };
  auto v1 = [&](const char* name, const double& m) { d[py::str(name)] = view_array<double>(1, dims, st, off(m), keep); };
  auto v3 = [&](const char* name, const Vec3d& m) { d[py::str(name)] = view_array<double>(2, dims, st, off(m), keep); };
  auto v9 = [&](const char* name, const Mat3d& m) { d[py::str(name)] = view_array<double>(3, dims, st, off(m), keep); };
  auto sum = [&](const char* name, auto get) {
    py::array a = new_array<double>(1, dims);
    double* o = array_data<double>(a);
    for (long r = 0; r < rows; ++r) o[r] = get(x[static_cast<size_t>(r)]);
    make_read_only(a);
    d[py::str(name)] = a;
  };
  static_assert(sizeof(long) == 8 && sizeof(bool) == 1, "k as int64, clipped as numpy bool");
  const S& r0 = x.front();
  d["k"] = view_array<std::int64_t>(1, dims, st, off(r0.k), keep);
  v1("t", r0.t), v3("b", r0.b), v3("v", r0.v), v3("b_d", r0.bd), v9("R", r0.R), v3("Omega", r0.Omega), v1("f", r0.f),
      v3("tau", r0.tau), v1("V_pos", r0.V_pos);
  sum("V_att", [](const S& y) { return y.V_att(); });
  v1("V_l", r0.V_l), v1("att_err", r0.att_err), v3("v_d", r0.vd), v3("phi", r0.phi), v9("R_d", r0.Rd),
      v3("Omega_d", r0.Omegad), v3("omega", r0.omega), v3("psi", r0.psi), v3("l", r0.l), v1("Phi", r0.Phi),
      v1("V_psi", r0.V_psi), v1("V_morse", r0.V_morse), v1("V_ct", r0.V_ct);
  sum("V", [](const S& y) { return y.V(); });
  v1("f_applied", r0.f_applied), v3("tau_applied", r0.tau_applied);
  d["clipped"] = view_array<bool>(1, dims, st, off(r0.clipped), keep);
  return d;
}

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
        py::gil_scoped_release nogil;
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

Trajectory simulate(const PyProblem& p, const std::string& scheme, const std::string& plant,
                    const std::optional<std::string>& mode) {
  Trajectory t;
  t.problem = p.pf;
  t.record = p.record;
  // the run goes back to the cache when its last holder (the trajectory, an array) is freed
  t.run = std::shared_ptr<SimulationRun>(p.cache->take().release(),
                                         [c = std::weak_ptr<SimulationCache>(p.cache)](SimulationRun* r) {
                                           std::unique_ptr<SimulationRun> u(r);
                                           if (const auto cache = c.lock()) cache->give(std::move(u));
                                         });
  {
    py::gil_scoped_release nogil;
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

Batch simulate_batch(const PyProblem& p, const py::object& b0, const py::object& R0, const py::object& Omega0,
                     const py::object& v0, const std::string& scheme_name, long threads, bool simd) {
  const auto snap = p.pf;
  const Problem& pb = snap->problem;
  Scheme scheme;
  if (!from_string(scheme_name, scheme))
    throw UsageError("--scheme: must be one of " + choices_text<Scheme>() + " (got " + scheme_name + ")");
  long M = -1;
  const std::vector<Vec3d> B = vec3_states(b0, "b0", M);
  const std::vector<Vec3d> W = vec3_states(Omega0, "Omega0", M);
  const std::vector<Vec3d> Vv = vec3_states(v0, "v0", M);
  std::vector<Mat3d> Rs;
  if (!R0.is_none()) {
    const auto arr = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(R0);
    if (!arr || arr.ndim() != 3 || arr.shape(1) != 3 || arr.shape(2) != 3)
      throw UsageError("R0: an array of shape (M, 3, 3)");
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
  }
  if (M < 0) throw UsageError("simulate_batch: give at least one of b0, R0, Omega0, v0");
  // each state through the scenario schema's own keys (finite; R0 a rotation, projected)
  std::vector<RigidBodyState<double>> x0(static_cast<size_t>(M));
  {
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
    for (long i = 0; i < M; ++i) {
      auto check = [&](const char* n, const KeyValue& v) {
        const std::string why = key(n).set(v);
        if (!why.empty()) throw UsageError(std::string(n) + "[" + std::to_string(i) + "]: " + why);
      };
      if (!B.empty()) check("b0", B[i]);
      if (!Vv.empty()) check("v0", Vv[i]);
      if (!W.empty()) check("Omega0", W[i]);
      if (!Rs.empty()) check("R0", Rs[i]);
      x0[i] = initial_state<double>(tmp);
    }
  }
  const long N1 = pb.steps() + 1;
  ArraySet set({static_cast<py::ssize_t>(M), static_cast<py::ssize_t>(N1)}, true);
  std::vector<RolloutResult> results(static_cast<size_t>(M));
  std::vector<RunSummary> summaries(static_cast<size_t>(M));
  std::string engine;
  {
    py::gil_scoped_release nogil;
    const int nthreads = std::max(1, std::min<int>(thread_count(threads), static_cast<int>(M)));
    // each run a problem with its initial state, flown by the rollout engine (SIMD lanes, each
    // bitwise rollout(), unless simd=False or the horizon is too long for them to pay)
    std::vector<Problem> runs(static_cast<size_t>(M), pb);
    std::vector<const Problem*> ptr(static_cast<size_t>(M));
    for (long i = 0; i < M; ++i) {
      Scenario& sc = runs[i].scenario;
      sc.b0 = x0[i].b;
      sc.v0 = x0[i].v;
      sc.R0 = x0[i].R;
      sc.Omega0 = x0[i].Omega;
      ptr[i] = &runs[i];
    }
    batch::EngineOptions opt;
    opt.lanes = simd;
    opt.threads = nthreads;
    batch::RolloutEngine eng(scheme, opt);
    eng.fly(ptr.data(), ptr.size(), [&](std::size_t i, const RolloutResult& res, const RolloutWorkspace<double>& ws) {
      results[i] = res;
      summaries[i] = summarize(pb, scheme, res, ws);
      set.fill(ws, res.rows, static_cast<py::ssize_t>(i * N1));
    });
    const batch::RolloutEngine::Plan& plan = eng.last();
    engine = plan.lane_groups > 0 ? std::string("batched rollout, ") + batch::to_string(eng.isa()) + ", " +
                                        std::to_string(eng.lanes()) + " lanes, " + batch::to_string(opt.batch.math) + " math"
                                  : std::string("scalar rollout");
    engine += " on " + std::to_string(plan.threads) + (plan.threads == 1 ? " thread" : " threads");
  }
  Batch b;
  b.engine = engine;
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

// ---------- the study commands ----------

py::object with_record(nlohmann::json j, const Problem& pb, const TuneSpec* spec = nullptr) {
  j.update(record_json(pb, spec));
  return to_py(j);
}

py::object reproduce(const PyProblem& p, bool quiet) {
  const auto snap = p.pf;
  nlohmann::json j;
  {
    py::gil_scoped_release nogil;
    j = study_json(run_study(snap->problem, quiet));
  }
  return with_record(std::move(j), snap->problem);
}

void require_integer_in(const char* option, long long x, long long lo, long long hi);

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
    py::gil_scoped_release nogil;
    const std::vector<StudyRollout> study = run_study(snap->problem, true);
    j = verify_json(verify_study(study, cvode, quiet, &sampling), sampling);
  }
  return with_record(std::move(j), snap->problem);
}

/// Stops a computation from a Python callback (its exception, or Ctrl-C seen there) through
/// the interrupt flag the computations poll; the Python error is raised after.
struct CallbackGuard {
  std::unique_ptr<py::error_already_set> error;
  ~CallbackGuard() {
    if (error) interrupt_signal().store(0);
  }
  void fail(py::error_already_set&& e) {
    if (!error) error = std::make_unique<py::error_already_set>(std::move(e));
    interrupt_signal().store(2);
  }
};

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
    py::gil_scoped_release nogil;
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

/// The command line's numeric option rules, with its messages.
void require_at_least(const char* option, double x, double lo) {
  if (!std::isfinite(x) || !(x >= lo))
    throw UsageError(std::string(option) + ": must be a finite number >= " + number_text(lo) + " (got " + number_text(x) + ")");
}
void require_integer_in(const char* option, long long x, long long lo, long long hi) {
  if (x < lo || x > hi)
    throw UsageError(std::string(option) + ": must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                     "] (got " + std::to_string(x) + ")");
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
    py::gil_scoped_release nogil;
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
    py::gil_scoped_release nogil;
    j = certificate_json(*snap, run_certify(*snap, n), n);
  }
  return with_record(std::move(j), snap->problem, snap->tune ? &*snap->tune : nullptr);
}

py::object gap(const PyProblem& p) {
  const auto snap = p.pf;
  nlohmann::json runs;
  {
    py::gil_scoped_release nogil;
    int failures = 0;
    runs = run_gap(snap->problem, {}, failures);
  }
  return with_record({{"runs", runs}}, snap->problem);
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
    py::gil_scoped_release nogil;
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

/// The rows of samples.csv (header `header`) as numpy column arrays: int64 for index,
/// failure_step, significant_increments, critical_point; uint64 for seed; str for status;
/// bool for the criteria and pass; float64 (the shortest text that reads back: exact) else.
py::dict samples_table(const std::string& header, const std::vector<std::string>& rows,
                       const std::vector<std::string>& criteria) {
  auto split = [](const std::string& line) {
    std::vector<std::string> f;
    std::size_t a = 0;
    while (true) {
      const std::size_t b = line.find(',', a);
      f.push_back(line.substr(a, b == std::string::npos ? std::string::npos : b - a));
      if (b == std::string::npos) return f;
      a = b + 1;
    }
  };
  const std::vector<std::string> names = split(header);
  const Py_intptr_t n = static_cast<Py_intptr_t>(rows.size());
  std::vector<std::vector<std::string>> cells(names.size());
  for (auto& c : cells) c.reserve(rows.size());
  for (const std::string& row : rows) {
    const std::vector<std::string> f = split(row);
    if (f.size() != names.size()) throw std::logic_error("campaign: a samples.csv row does not match its header");
    for (std::size_t c = 0; c < f.size(); ++c) cells[c].push_back(f[c]);
  }
  auto is = [](const std::string& x, std::initializer_list<const char*> set) {
    for (const char* s : set)
      if (x == s) return true;
    return false;
  };
  py::dict d;
  for (std::size_t c = 0; c < names.size(); ++c) {
    const std::string& name = names[c];
    const auto& col = cells[c];
    py::array a;
    if (name == "status") {
      py::list l;
      for (const std::string& x : col) l.append(py::str(x));
      a = py::module_::import("numpy").attr("array")(l, "dtype"_a = "U");
    } else if (name == "seed") {
      a = new_array<std::uint64_t>(1, &n);
      auto* o = array_data<std::uint64_t>(a);
      for (Py_intptr_t i = 0; i < n; ++i) o[i] = std::stoull(col[i]);
    } else if (is(name, {"index", "failure_step", "significant_increments", "critical_point"})) {
      a = new_array<std::int64_t>(1, &n);
      auto* o = array_data<std::int64_t>(a);
      for (Py_intptr_t i = 0; i < n; ++i) o[i] = std::stoll(col[i]);
    } else if (name == "pass" || std::find(criteria.begin(), criteria.end(), name) != criteria.end()) {
      a = new_array<bool>(1, &n);
      auto* o = array_data<bool>(a);
      for (Py_intptr_t i = 0; i < n; ++i) o[i] = col[i] == "1";
    } else {
      a = new_array<double>(1, &n);
      auto* o = array_data<double>(a);
      for (Py_intptr_t i = 0; i < n; ++i) {  // from_chars: independent of the C locale, the writer's to_chars inverse
        const std::string& c = col[i];
        if (std::from_chars(c.data(), c.data() + c.size(), o[i]).ec != std::errc())
          o[i] = c == "nan" ? std::nan("") : c == "inf" ? HUGE_VAL : c == "-inf" ? -HUGE_VAL : std::nan("");
      }
    }
    d[py::str(name)] = a;
  }
  return d;
}

/// ftstune campaign from Python: the same setup (cli/campaign_run.hpp) and store, into `out`
/// or a temporary directory removed afterwards.
py::object campaign_py(const PyProblem& p, const std::optional<long>& samples, const std::optional<std::int64_t>& seed,
                       int threads, const std::optional<std::string>& out, const std::string& shard, bool resume,
                       bool no_fsync, double manifest_interval, const py::object& progress, bool simd) {
  if (samples) require_integer_in("--samples", *samples, 1, 1000000000000LL);
  if (seed) require_integer_in("--seed", *seed, 0, 9223372036854775807LL);
  require_integer_in("--threads", threads, 0, max_threads());
  require_at_least("--manifest-interval", manifest_interval, 0);
  const auto snap = p.pf;
  CampaignRequest req;
  req.samples = samples;
  req.seed = seed;
  req.shard = shard;
  req.resume = resume;
  req.durable = out && !no_fsync;  // a temporary directory needs no fsync
  req.manifest_interval_s = manifest_interval;
  req.lanes = simd;
  CampaignSetup setup = prepare_campaign(*snap, req);
  // the directory: out (checked as the command line does) or a fresh temporary one
  std::string dir;
  struct TempDir {
    std::string path;
    ~TempDir() {
      std::error_code ec;
      if (!path.empty()) std::filesystem::remove_all(path, ec);
    }
  } temp;
  if (out) {
    check_output_directory(*out);
    dir = *out;
  } else {
    std::string tmpl = (std::filesystem::temp_directory_path() / "ftstune-campaign-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw std::runtime_error("campaign: cannot make a temporary directory in " + tmpl);
    dir = temp.path = tmpl;
  }
  // the records in index order, as samples.csv gets them
  std::vector<std::string> rows;
  campaign::Finisher& fin = setup.options.finisher;
  fin.record = [inner = fin.record, &rows](std::uint64_t i, const exec::Record& r) {
    rows.push_back(r.row);
    if (inner) inner(i, r);
  };
  CallbackGuard guard;
  setup.options.exec.should_stop = [&guard] {  // Ctrl-C (and a failed callback) stops the campaign
    py::gil_scoped_acquire gil;
    if (!guard.error && PyErr_CheckSignals() != 0) guard.fail(py::error_already_set());
    return static_cast<bool>(guard.error);
  };
  if (!progress.is_none())
    setup.options.on_progress = [&progress, &guard](std::uint64_t done, std::uint64_t before, std::uint64_t owned) {
      py::gil_scoped_acquire gil;
      if (guard.error) return;
      try {
        progress(done + before, owned);
      } catch (py::error_already_set& e) {
        guard.fail(std::move(e));
      }
    };
  campaign::CampaignResult r;
  {
    py::gil_scoped_release nogil;
    exec::ThreadExecutor ex(thread_count(threads));
    r = run_campaign(setup.spec, setup.sample_function(), dir, ex, setup.options);
  }
  if (guard.error) throw *guard.error;
  using campaign::CampaignStatus;
  if (r.status == CampaignStatus::kBadInput) throw UsageError(r.message);
  if (r.status == CampaignStatus::kInterrupted) throw Interrupted(r.message);
  if (!r.ok()) throw std::runtime_error("campaign: " + r.message);
  py::dict d;
  if (r.status == CampaignStatus::kComplete) {
    if (out) {
      py::gil_scoped_release nogil;
      draw_campaign_figures(*out, setup.report->axes());  // the CLI's images too (cli/figures.cpp)
    }
    d = to_py(nlohmann::json::parse(campaign::summary_json(setup.spec, r.summary))).cast<py::dict>();
    d["table"] = samples_table(setup.spec.csv_header, rows, setup.model->criteria());
  }
  d["status"] = campaign::to_string(r.status);
  d["out"] = out ? py::object(py::str(*out)) : py::object(py::none());
  d["samples_computed"] = r.samples_computed;
  return std::move(d);
}

/// Seconds of each of `repeats` bare C++ rollouts (workspace prepared once, outside the
/// timing): the baseline of the Python overhead benchmark (python/bench_overhead.py).
std::vector<std::pair<double, double>> bench_rollout(const PyProblem& p, const std::string& scheme_name, int repeats) {
  Scheme scheme;
  if (!from_string(scheme_name, scheme)) throw UsageError("--scheme: must be one of " + choices_text<Scheme>());
  const auto snap = p.pf;
  const Problem& pb = snap->problem;
  py::gil_scoped_release nogil;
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
    } catch (const InputError& e) {  // ProblemError, UsageError: bad input (src/errors.hpp)
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const Interrupted& e) {
      PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    }
  });

  py::class_<PyProblem>(m, "Problem",
                        "A problem file (TOML) as the command line reads it: its text, the overrides applied\n"
                        "(as --set) and the validated problem. Made by ftstune.load and ftstune.loads.")
      .def("set", &PyProblem::set, py::arg("key"), py::arg("value"),
           "Sets one problem field, exactly as `--set key=value` (the same validation; on a\n"
           "ValueError the problem is unchanged). value: bool, int, float, str (the text after '='\n"
           "of --set) or a list / numpy array of numbers (a vector or a 3x3 matrix).")
      .def("get", &PyProblem::get, py::arg("key"),
           "The value of a field ('section.key', e.g. 'discrete.kl' or 'scenario.R0') as it would be\n"
           "written: float, int, bool, str, or a list (3-vectors, 3x3 matrices as lists of rows).\n"
           "A whole section ('discrete') is a dict. Unknown keys raise ValueError.")
      .def("to_toml", [](const PyProblem& p) { return problem_file_toml(*p.pf); },
           "The whole problem as TOML that ftstune.loads (and the command line) reads back to the\n"
           "same values (17 significant digits).")
      .def("to_dict", [](const PyProblem& p) { return to_py(problem_json(p.pf->problem, p.pf->tune ? &*p.pf->tune : nullptr)); },
           "The problem record every JSON output carries ({'source': ..., 'plant': {...}, ...}).")
      .def("copy", [](const PyProblem& p) { return p; }, "An independent copy.")
      .def_property_readonly("source", [](const PyProblem& p) { return p.pf->problem.source; },
                             "The file name (or the name given to loads).")
      .def_property_readonly("overrides", [](const PyProblem& p) { return p.sets; },
                             "The 'section.key=value' overrides applied so far, in order.")
      .def_property_readonly("steps", [](const PyProblem& p) { return p.pf->problem.steps(); },
                             "N = tf / dt: a trajectory has N + 1 rows.")
      .def("__repr__", [](const PyProblem& p) {
        return "<ftstune.Problem " + p.pf->problem.source + ", dt " + number_text(p.pf->problem.scenario.dt) + ", tf " +
               number_text(p.pf->problem.scenario.tf) + ", " + std::to_string(p.sets.size()) + " overrides>";
      });

  m.def("load", &load, py::arg("path") = py::none(), py::arg("set") = py::none(), py::arg("dt") = py::none(),
        py::arg("tf") = py::none(),
        "Loads and validates a problem file like the command line's PROBLEM argument (path None:\n"
        "the paper problem problems/paper-helix.toml of the source tree). set: {'section.key':\n"
        "value} overrides applied as --set; dt, tf: as --dt, --tf. Bad input raises ValueError\n"
        "with the command line's message, naming the file and the key.");
  m.def("loads", &loads, py::arg("toml_text"), py::arg("set") = py::none(), py::arg("name") = "<string>",
        py::arg("dt") = py::none(), py::arg("tf") = py::none(),
        "Parses problem text with the same validation as load; name appears in messages and as\n"
        "the problem's source.");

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
        py::arg("mode") = py::none(),
        "One closed loop, as `ftstune simulate`: scheme 'discrete' (eqs 47, 80) or 'continuous'\n"
        "(eqs 90, 91, sampled); plant 'lgvi' (the discrete model, eq 15) or 'cvode' (SUNDIALS\n"
        "CVODE); mode (cvode only) 'sampled' or 'continuous', None: the problem's cvode.mode.\n"
        "The arrays equal trajectory.csv's columns to the last bit; summary equals summary.json.\n"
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
        "the thread pool (threads 0: all cores) with the GIL released: through the batched SIMD\n"
        "rollout (exact math, lanes bitwise equal to the scalar one) when the problem and scheme\n"
        "allow it (the discrete scheme without sensor noise or actuator model) and simd is True,\n"
        "else the scalar rollout; Batch.engine says which.");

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
  m.def("tune", &tune, py::arg("problem"), py::arg("optimizer") = py::none(), py::arg("max_evals") = 2000,
        py::arg("time_limit") = 300.0, py::arg("seed") = 1, py::arg("threads") = 0, py::arg("multistart") = 1,
        py::arg("local") = py::none(), py::arg("out") = py::none(), py::arg("progress") = py::none(),
        "Tunes the gains of the problem's [tune] section, as `ftstune tune`: the content of --json\n"
        "(optimizer, seed, status, evaluations, initial_cost, final_cost, history, problem,\n"
        "versions) plus 'tuned' (a Problem), 'tuned_toml' (the text --out writes, also written to\n"
        "out when given), 'requirements' and 'requirements_met'. progress(evaluations, best_cost,\n"
        "seconds) is called with the GIL held; an exception it raises (or Ctrl-C) stops the tuning\n"
        "and is raised here. A failed optimisation raises ftstune.SolverError. Releases the GIL.");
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
  m.def("campaign", &campaign_py, py::arg("problem"), py::arg("samples") = py::none(), py::arg("seed") = py::none(),
        py::arg("threads") = 0, py::arg("out") = py::none(), py::arg("shard") = "0/1", py::arg("resume") = false,
        py::arg("no_fsync") = false, py::arg("manifest_interval") = 1.0, py::arg("progress") = py::none(),
        py::arg("simd") = true,
        "Monte Carlo verification over the problem's [campaign] population, as `ftstune campaign`\n"
        "(simd=False: every sample through the scalar rollout, as --no-simd; the same records)\n"
        "(samples, seed: campaign.samples / campaign.seed; threads 0: all cores): the content of\n"
        "summary.json (samples, seed, passed, failures, failure_probability with its\n"
        "Clopper-Pearson interval, criteria, quantiles, ...) plus 'table', samples.csv as a dict\n"
        "of numpy columns (index, failure_step, ... int64; seed uint64; status str; the\n"
        "criteria and pass bool; the rest float64, equal to the file's numbers), 'status',\n"
        "'out' and 'samples_computed'. out: the campaign directory, written exactly as the\n"
        "command line writes it (absent or empty unless resume); None: a temporary one,\n"
        "removed. shard 'I/N' (status 'shard complete', no summary: merge with the command\n"
        "line). progress(done, total) is called with the GIL held; an exception it raises (or\n"
        "Ctrl-C) stops the campaign and is raised here. Releases the GIL.");
  m.def("_bench_rollout", &bench_rollout, py::arg("problem"), py::arg("scheme") = "discrete", py::arg("repeats") = 50,
        "[(rollout, rollout + summary)] seconds of each C++ rollout on a prepared workspace, alone and\n"
        "with the run summary and its JSON (no arrays): the baselines of python/bench_overhead.py.");
  m.def("max_threads", &max_threads, "The most threads any call may ask for (4 x the cores).");
}
