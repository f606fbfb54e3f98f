// numpy arrays of the Python module (python/arrays.hpp).
#include "python/arrays.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ftstune::python {

namespace {
template <class V>
void put3(const V& v, double* o) {
  o[0] = v(0), o[1] = v(1), o[2] = v(2);
}
void put9(const Mat3d& M, double* o) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) o[3 * i + j] = M(i, j);
}
}  // namespace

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

ArraySet::ArraySet(std::initializer_list<py::ssize_t> lead, bool padded) {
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

void ArraySet::fill(const RolloutWorkspace<double>& ws, long rows, py::ssize_t first) {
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

py::dict ArraySet::to_dict() const {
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

}  // namespace ftstune::python
