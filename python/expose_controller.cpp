// ftstune.Controller: the controller one step at a time (embed/, include/ftstune/controller.hpp)
// for a simulator of one's own in Python.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "cli/problem_file.hpp"
#include "embed/controller_internal.hpp"
#include "python/module.hpp"

namespace ftstune::python {

namespace {
PyObject* controller_error = nullptr;

using embed::Command;
using embed::Controller;
using embed::StepStatus;

const char* status_name(StepStatus s) {
  switch (s) {
    case StepStatus::ok: return "ok";
    case StepStatus::state: return "state";
    case StepStatus::order: return "order";
    case StepStatus::horizon: return "horizon";
    case StepStatus::law: return "law";
    case StepStatus::not_finite: return "not_finite";
    case StepStatus::reference: return "reference";
  }
  return "?";
}

/// `n` doubles from a sequence or array of that many (any shape: R as 3x3 or 9), else ValueError.
template <size_t N>
std::array<double, N> doubles(const py::handle& v, const char* name) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(v);
  } catch (const py::error_already_set&) {
  }
  if (!a || static_cast<size_t>(a.size()) != N)
    throw py::value_error(std::string(name) + ": " + std::to_string(N) + " numbers are required" +
                          (N == 9 ? " (a 3x3 matrix, row-major when flat)" : ""));
  std::array<double, N> out;
  for (size_t i = 0; i < N; ++i) out[i] = a.data()[i];
  return out;
}

embed::State state_of(const py::handle& b, const py::handle& v, const py::handle& R, const py::handle& Omega) {
  embed::State x;
  x.b = doubles<3>(b, "b");
  x.v = doubles<3>(v, "v");
  x.R = doubles<9>(R, "R");
  x.Omega = doubles<3>(Omega, "Omega");
  return x;
}

template <size_t Rows>
std::array<std::array<double, 3>, Rows> rows_of(const py::handle& v, const char* name) {
  const std::array<double, 3 * Rows> flat = doubles<3 * Rows>(v, name);
  std::array<std::array<double, 3>, Rows> out;
  for (size_t i = 0; i < Rows; ++i)
    for (size_t d = 0; d < 3; ++d) out[i][d] = flat[3 * i + d];
  return out;
}

py::tuple command(Controller& c, StepStatus s, const Command& cmd) {
  if (s != StepStatus::ok) {
    py::object e = py::reinterpret_borrow<py::object>(controller_error)(c.error());
    e.attr("status") = status_name(s);
    PyErr_SetObject(controller_error, e.ptr());
    throw py::error_already_set();
  }
  py::array_t<double> tau(3);
  for (size_t i = 0; i < 3; ++i) tau.mutable_data()[i] = cmd.tau[i];
  return py::make_tuple(cmd.f, tau);
}

py::array vec(const std::array<double, 3>& a) {
  py::array_t<double> out(3);
  for (size_t i = 0; i < 3; ++i) out.mutable_data()[i] = a[i];
  return out;
}

Controller make(const py::object& problem, const std::string& scheme) {
  embed::Scheme s;
  if (scheme == "discrete") s = embed::Scheme::discrete;
  else if (scheme == "continuous") s = embed::Scheme::continuous;
  else throw py::value_error("scheme: must be 'discrete' or 'continuous' (got '" + scheme + "')");
  if (py::isinstance<PyProblem>(problem)) return embed::controller_for(problem.cast<const PyProblem&>().pf->problem, s);
  if (!py::hasattr(problem, "__fspath__") && !py::isinstance<py::str>(problem) && !py::isinstance<py::bytes>(problem))
    throw py::type_error("problem: an ftstune.Problem or a problem file's path (str or os.PathLike), not " +
                         py::str(problem.get_type().attr("__name__")).cast<std::string>());
  return embed::controller_for(load_problem_file(path_text(problem)).problem, s);
}
}  // namespace

void expose_controller(py::module_& m) {
  controller_error = PyErr_NewExceptionWithDoc(
      "ftstune.ControllerError",
      "A controller step that cannot give a command; .status says why: 'state' (not finite, or R\n"
      "not a rotation), 'order' (k out of order), 'horizon' (k past the problem's reference),\n"
      "'law' (the law is undefined at this state), 'not_finite' (overflow), 'reference' (the\n"
      "window given to step_reference).",
      PyExc_RuntimeError, nullptr);
  m.attr("ControllerError") = py::handle(controller_error);

  py::class_<Controller>(m, "Controller",
                         "The tuned controller one step at a time, for a simulator of your own: the laws\n"
                         "(47), (80) of the discrete scheme (or the sampled continuous one) with the\n"
                         "problem's reference. Steps come in order (k = 0 starts, then 1, 2, ...): the\n"
                         "controller keeps the rollout's prediction memory. Stepping along a trajectory\n"
                         "simulate computed (its b, v, R, Omega) gives its f and tau bit for bit.")
      .def(py::init(&make), py::arg("problem"), py::arg("scheme") = "discrete",
           "problem: an ftstune.Problem or a problem file's path; scheme: 'discrete' or 'continuous'.")
      .def(
          "step",
          [](Controller& c, long k, const py::handle& b, const py::handle& v, const py::handle& R, const py::handle& Omega) {
            const embed::State x = state_of(b, v, R, Omega);
            Command cmd;
            const StepStatus s = c.step(k, x, cmd);
            return command(c, s, cmd);
          },
          py::arg("k").noconvert(), py::arg("b"), py::arg("v"), py::arg("R"), py::arg("Omega"),
          "Step k on the measured state (b, v: 3; R: 3x3 body to inertial; Omega: 3, body) ->\n"
          "(f, tau): thrust (N) and body torque (N m, an array of 3). ControllerError when no\n"
          "command can be given (its .status and message say why).")
      .def(
          "step_reference",
          [](Controller& c, long k, const py::handle& b, const py::handle& v, const py::handle& R, const py::handle& Omega,
             const py::handle& bd, const py::handle& vd, const py::handle& ad, const py::object& heading) {
            const embed::State x = state_of(b, v, R, Omega);
            embed::ReferenceWindow w;
            w.b = rows_of<5>(bd, "bd");
            w.v = rows_of<3>(vd, "vd");
            w.a = rows_of<3>(ad, "ad");
            if (!heading.is_none()) {
              w.heading = rows_of<3>(heading, "heading");
              w.has_heading = true;
            }
            Command cmd;
            const StepStatus s = c.step(k, x, w, cmd);
            return command(c, s, cmd);
          },
          py::arg("k"), py::arg("b"), py::arg("v"), py::arg("R"), py::arg("Omega"), py::arg("bd"), py::arg("vd"),
          py::arg("ad"), py::arg("heading") = py::none(),
          "Step k with your own reference on the controller's grid t_j = j dt: bd (5x3) b_d at\n"
          "t_k .. t_k+4, vd and ad (3x3) at t_k .. t_k+2, heading (3x3, b1c at t_k .. t_k+2; None:\n"
          "the problem's options.heading).")
      .def_property_readonly(
          "diagnostics",
          [](const Controller& c) -> py::object {
            const embed::Diagnostics& d = c.diagnostics();
            if (d.k < 0) return py::none();
            py::dict out;
            out["k"] = d.k;
            out["bd"] = vec(d.bd);
            out["vd"] = vec(d.vd);
            out["phi"] = vec(d.phi);
            py::array_t<double> Rd({3, 3});
            for (size_t i = 0; i < 9; ++i) Rd.mutable_data()[i] = d.Rd[i];
            out["Rd"] = Rd;
            out["Omegad"] = vec(d.Omegad);
            out["omega"] = vec(d.omega);
            out["psi"] = vec(d.psi);
            out["V_pos"] = d.V_pos;
            out["V_l"] = d.V_l;
            out["V_psi"] = d.V_psi;
            out["V_morse"] = d.V_morse;
            out["V_ct"] = d.V_ct;
            out["Phi"] = d.Phi;
            out["att_err"] = d.att_err;
            return std::move(out);
          },
          "The last successful step's reference (bd, vd) and law quantities (simulate's trajectory\n"
          "columns: phi, Rd,\n"
          "Omegad, omega, psi, V_pos, V_l, V_psi, V_morse, V_ct, Phi, att_err), or None.")
      .def_property_readonly("steps", &Controller::steps, "N = tf / dt of the problem's reference.")
      .def_property_readonly("dt", &Controller::dt, "The time step (s).")
      .def("reset", &Controller::reset, "Forgets every step: the next is k = 0.");
}

}  // namespace ftstune::python
