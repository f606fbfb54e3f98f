#pragma once
// What the parts of the Python module share (python/expose_*.cpp): conversions from JSON and
// to the text of --set, the Problem type (a problem file's text, overrides and validated
// snapshot), the guard that lets a Python callback stop a computation, and the command line's
// numeric option rules. Everything is in ftstune::python; PYBIND11_MODULE (ftstune_module.cpp)
// calls one expose_* function per area.
#include <pybind11/pybind11.h>

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/output.hpp"
#include "cli/results.hpp"
#include "src/errors.hpp"
#include "src/interrupt.hpp"

namespace ftstune::python {

namespace py = pybind11;

/// ftstune.SolverError (set at module import).
extern PyObject* solver_error;

/// j as Python objects (dict, list, str, int, float, bool, None).
py::object to_py(const nlohmann::json& j);
/// x as --set reads it back exactly (17 significant digits; nan, inf, -inf).
std::string number_text(double x);
/// A Python value as the text after "key=" of --set (bool, int, float, str, a list or numpy
/// array of them, a dict as a TOML inline table); TypeError for anything else, ValueError for
/// values nested more than 16 deep (`depth`: the nesting so far). A top-level str is --set's
/// text (TOML, else a bare string); a str inside a list or dict is a quoted TOML string.
std::string value_text(const py::handle& v, const std::string& key, int depth = 0);
/// key = value as --set overrides: a dict sets each of its keys, recursively, merging as a
/// dotted key does ({"tune": {"cost": {"position": 3}}} is tune.cost.position=3); a list (of
/// dicts: an array of tables, [[tune.requirement]]) replaces the value; anything else one key.
void add_sets(std::vector<std::string>& out, const std::string& key, const py::handle& value, int depth = 0);
/// A path argument as text: str, bytes or os.PathLike (TypeError otherwise).
std::string path_text(const py::object& path);
/// {"section.key": value, "section": {...}} as --set overrides.
std::vector<std::string> set_list(const py::object& set);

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

/// A problem file as the command line reads it: its text, its name and the overrides
/// applied, and the validated result.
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

  /// Parses text with sets again (the loader's validation).
  void reload();
  /// One more override, as --set key=value; unchanged on a ValueError.
  void set(const std::string& key, const py::handle& value);
  /// A field ('section.key') or a whole section as written.
  py::object get(const std::string& key) const;
};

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

/// A long computation called from Python: the GIL released and, while it runs, SIGINT and
/// SIGTERM set the interrupt flag the computations poll, so Ctrl-C stops it at its next poll
/// (raising KeyboardInterrupt) instead of waiting for Python's handler, which only runs when
/// the call returns. Python's handlers are restored after; a signal that arrived but was not
/// seen by the computation is handed back to Python (PyErr_SetInterrupt). Nested calls share
/// the outer one's handler. Construct with the GIL held.
class LongCall {
 public:
  LongCall();
  ~LongCall();
  LongCall(const LongCall&) = delete;
  LongCall& operator=(const LongCall&) = delete;

 private:
  struct Handlers;
  std::unique_ptr<Handlers> saved_;  // null for a nested call
  std::unique_ptr<py::gil_scoped_release> nogil_;
};

/// The command line's numeric option rules, with its messages (UsageError).
void require_at_least(const char* option, double x, double lo);
void require_integer_in(const char* option, long long x, long long lo, long long hi);

/// j with the problem record every JSON output carries, as Python objects.
py::object with_record(nlohmann::json j, const Problem& pb, const TuneSpec* spec = nullptr);

void expose_problem(py::module_& m);
void expose_simulate(py::module_& m);
void expose_study(py::module_& m);
void expose_tune(py::module_& m);
void expose_campaign(py::module_& m);
void expose_controller(py::module_& m);

}  // namespace ftstune::python
