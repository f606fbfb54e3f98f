// The Python module's conversions and its Problem type (python/module.hpp), and ftstune.load,
// ftstune.loads and the Problem class.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "cli/command.hpp"
#include "python/module.hpp"
#include "src/atomic_file.hpp"
#include "src/problem_io.hpp"

namespace ftstune::python {

PyObject* solver_error = nullptr;

/// A new reference to j as Python objects, through the C API (the summary of every simulate
/// is converted when read: no intermediate std::string or pybind11 handles).
namespace {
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
}  // namespace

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

namespace {
/// A TOML basic string: "..." with the escapes TOML requires.
std::string toml_string(const std::string& x) {
  std::string s = "\"";
  for (const unsigned char c : x) {
    switch (c) {
      case '"': s += "\\\""; break;
      case '\\': s += "\\\\"; break;
      case '\n': s += "\\n"; break;
      case '\t': s += "\\t"; break;
      case '\r': s += "\\r"; break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          s += buf;
        } else {
          s += static_cast<char>(c);
        }
    }
  }
  return s + "\"";
}

/// A key of an inline table: bare when TOML allows, else quoted.
std::string toml_key(const std::string& k) {
  const bool bare = !k.empty() && k.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-") ==
                                      std::string::npos;
  return bare ? k : toml_string(k);
}

std::string value_text_at(const py::handle& v, const std::string& key, int depth, bool nested) {
  // values nested deeper than a problem file allows (16, the loader's rule) are refused here,
  // before the recursion could exhaust the stack
  if (depth > 16)
    throw py::value_error(key + ": lists nested more than 16 deep cannot be a problem value");
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::str>(v)) {
    const std::string x = v.cast<std::string>();
    return nested ? toml_string(x) : x;  // top level as the CLI: TOML, else a bare string
  }
  if (py::isinstance<py::int_>(v)) {
    // beyond TOML's 64-bit integers: the nearest double (a number, as a file's 1e30)
    const py::int_ i = py::reinterpret_borrow<py::int_>(v);
    if (i < py::int_(INT64_MIN) || i > py::int_(INT64_MAX)) return number_text(py::float_(py::reinterpret_borrow<py::object>(v)).cast<double>());
    return py::str(v).cast<std::string>();
  }
  if (py::isinstance<py::float_>(v)) return number_text(v.cast<double>());
  py::module_ np = py::module_::import("numpy");
  if (py::isinstance(v, np.attr("ndarray"))) return value_text_at(v.attr("tolist")(), key, depth, nested);
  if (py::isinstance(v, np.attr("generic"))) return value_text_at(v.attr("item")(), key, depth, nested);
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    std::string s = "[";
    bool first = true;
    for (const py::handle& x : v) {
      s += (first ? "" : ", ") + value_text_at(x, key, depth + 1, true);
      first = false;
    }
    return s + "]";
  }
  if (py::isinstance<py::dict>(v)) {
    std::string s = "{";
    bool first = true;
    for (const auto& [k, x] : v.cast<py::dict>()) {
      if (!py::isinstance<py::str>(k)) throw py::type_error(key + ": a dict's keys must be str");
      const std::string name = k.cast<std::string>();
      s += (first ? "" : ", ") + toml_key(name) + " = " + value_text_at(x, key + "." + name, depth + 1, true);
      first = false;
    }
    return s + "}";
  }
  throw py::type_error(key + ": a value of type " + py::str(v.get_type().attr("__name__")).cast<std::string>() +
                       " cannot be a problem value (bool, int, float, str, a list or a dict of them)");
}
}  // namespace

std::string value_text(const py::handle& v, const std::string& key, int depth) {
  return value_text_at(v, key, depth, false);
}

void add_sets(std::vector<std::string>& out, const std::string& key, const py::handle& value, int depth) {
  // a dict sets each of its keys (merging, as a dotted key does): {"tune": {"cost": {"position":
  // 3}}} is tune.cost.position=3, and the cost's other weights keep their values
  if (py::isinstance<py::dict>(value)) {
    if (depth > 16) throw py::value_error(key + ": dicts nested more than 16 deep cannot be a problem value");
    for (const auto& [k, v] : value.cast<py::dict>()) {
      if (!py::isinstance<py::str>(k)) throw py::type_error(key + ": a dict's keys must be str");
      add_sets(out, key + "." + k.cast<std::string>(), v, depth + 1);
    }
    return;
  }
  out.push_back(key + "=" + value_text(value, key));
}

std::string path_text(const py::object& path) {
  return py::module_::import("os").attr("fspath")(path).cast<std::string>();  // str, bytes, os.PathLike
}

std::vector<std::string> set_list(const py::object& set) {
  std::vector<std::string> out;
  if (set.is_none()) return out;
  if (!py::isinstance<py::dict>(set)) throw py::type_error("set: a dict {\"section.key\": value} or {\"section\": {...}}");
  for (const auto& [k, v] : set.cast<py::dict>()) add_sets(out, py::str(k).cast<std::string>(), v);
  return out;
}

// ---------- Problem ----------

void PyProblem::reload() {
  pf = std::make_shared<const ProblemFile>(read_problem_file(ProblemDocument::parse(text, name, sets)));
  record = std::make_shared<RecordCache>();
}

void PyProblem::set(const std::string& key, const py::handle& value) {
  const size_t before = sets.size();
  add_sets(sets, key, value);
  try {
    reload();
  } catch (...) {
    sets.resize(before);
    throw;
  }
}

py::object PyProblem::get(const std::string& key) const {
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


py::object with_record(nlohmann::json j, const Problem& pb, const TuneSpec* spec) {
  j.update(record_json(pb, spec));
  return to_py(j);
}

namespace {
std::vector<std::string> with_grid(std::vector<std::string> sets, const std::optional<double>& dt,
                                   const std::optional<double>& tf) {
  if (dt) sets.push_back("scenario.dt=" + number_text(*dt));
  if (tf) sets.push_back("scenario.tf=" + number_text(*tf));
  return sets;
}

PyProblem load(const py::object& path_in, const py::object& set, std::optional<double> dt, std::optional<double> tf) {
  const std::string path = path_in.is_none() ? source_file("problems/paper-helix.toml") : path_text(path_in);
  PyProblem p;
  p.sets = with_grid(set_list(set), dt, tf);
  p.pf = std::make_shared<const ProblemFile>(read_problem_file(ProblemDocument::load(path, p.sets)));  // the file's checks and the loader's
  p.text = read_file(path, ProblemDocument::kMaxProblemFileBytes);  // the text the loader just accepted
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

}  // namespace

void expose_problem(py::module_& m) {
  py::class_<PyProblem>(m, "Problem",
                        "A problem file (TOML) as the command line reads it: its text, the overrides applied\n"
                        "(as --set) and the validated problem. Made by ftstune.load and ftstune.loads.")
      .def("set", &PyProblem::set, py::arg("key"), py::arg("value"),
           "Sets one problem field, exactly as `--set key=value` (the same validation; on a\n"
           "ValueError the problem is unchanged). value: bool, int, float, str (the text after '='\n"
           "of --set), a list / numpy array of numbers (a vector or a 3x3 matrix), a dict (a table:\n"
           "set('tune.cost', {'effort': 1.0})) or a list of dicts (an array of tables:\n"
           "set('tune.requirement', [{'figure': 'settling_time', 'relation': '<=', 'bound': 1.5}])).\n"
           "A whole section from a dict sets each of its keys (the others keep their values):\n"
           "set('tune', {'parameters': [...], 'requirement': [...]}), set('campaign', {...}).")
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
        "value} (or {'section': {...}}, as Problem.set) overrides applied as --set; dt, tf: as\n"
        "--dt, --tf. A missing file raises FileNotFoundError; bad input raises ValueError with\n"
        "the command line's message, naming the file and the key.");
  m.def("loads", &loads, py::arg("toml_text"), py::arg("set") = py::none(), py::arg("name") = "<string>",
        py::arg("dt") = py::none(), py::arg("tf") = py::none(),
        "Parses problem text with the same validation as load; name appears in messages and as\n"
        "the problem's source.");

}

}  // namespace ftstune::python
