#pragma once
// numpy arrays over C++ memory: a view keeps its owner alive through its base object.
#include <cstddef>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

namespace coni::python {

// A read-only float64 view of `count` values `stride_bytes` apart from `first`, owned by `base`.
inline pybind11::array viewDoubles(const double* first, std::size_t count, std::size_t stride_bytes, pybind11::handle base) {
  static const double none = 0.0;  // a zero-length view still needs a pointer
  pybind11::array view(pybind11::dtype::of<double>(), {static_cast<pybind11::ssize_t>(count)},
                       {static_cast<pybind11::ssize_t>(stride_bytes)}, count ? first : &none, base);
  pybind11::detail::array_proxy(view.ptr())->flags &= ~pybind11::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return view;
}

// A structured array (one float64 field a column, in order) that takes over `values` (row-major,
// rows x names.size()) without copying them.
inline pybind11::array structuredRows(const std::vector<std::string>& names, std::vector<double>&& values) {
  pybind11::list fields;
  for (const std::string& name : names) fields.append(pybind11::make_tuple(name, "<f8"));
  const pybind11::dtype row = pybind11::dtype::from_args(fields);
  const std::size_t width = names.size(), rows = width ? values.size() / width : 0;
  auto* owned = new std::vector<double>(std::move(values));
  pybind11::capsule owner(owned, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return pybind11::array(row, {static_cast<pybind11::ssize_t>(rows)}, {static_cast<pybind11::ssize_t>(width * sizeof(double))},
                         owned->data(), owner);
}

}  // namespace coni::python
