#pragma once
// numpy arrays of the Python module: owned arrays made by numpy's C API (no shape vectors),
// the column groups of trajectory.csv, the arrays of a run or a batch filled from rollout rows
// (ArraySet), and read-only views into a run's rows that keep them alive (view_arrays).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <type_traits>
#include <vector>

#include "src/step_record.hpp"

namespace ftstune::python {

namespace py = pybind11;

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
inline void make_read_only(const py::array& a) { py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_; }

/// The float64 column groups of trajectory.csv: name and width (1, 3 or 9 = row-major 3x3),
/// in the order ArraySet::fill writes them.
struct Column {
  const char* name;
  int width;
};
const std::vector<Column>& columns();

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

  ArraySet(std::initializer_list<py::ssize_t> lead, bool padded);
  /// Copies rows 0..rows−1 of ws to row offset `first` (run i of a batch: first = i (N+1)),
  /// one column at a time (in the order of columns(); sequential writes, faster than a row
  /// at a time into 28 arrays).
  void fill(const RolloutWorkspace<double>& ws, long rows, py::ssize_t first);
  /// The arrays by name, read-only.
  py::dict to_dict() const;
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
py::dict view_arrays(const std::vector<StepRecord<double>>& x, long rows, const py::object& keep);

}  // namespace ftstune::python
