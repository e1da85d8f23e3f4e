// Python bindings of the fixture core: laws, generators, rotations.
// Validation happens here (ValueError naming the argument); the C++ per-tick calls then run
// on already-checked, contiguous data.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "psvf/core/fixture_generators.hpp"
#include "psvf/core/linear_fixture.hpp"
#include "psvf/core/positive_span_fixture.hpp"
#include "psvf/core/rotations.hpp"
#include "psvf/core/status.hpp"

namespace py = pybind11;

namespace psvf::bindings {
namespace {

using CArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using FArray = py::array_t<double, py::array::f_style | py::array::forcecast>;
using Eigen::Index;

[[noreturn]] void fail(const std::string& s) { throw std::invalid_argument(s); }

std::string shape_str(const py::array& a) {
  std::ostringstream s;
  s << "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (i) s << ", ";
    s << a.shape(i);
  }
  if (a.ndim() == 1) s << ",";
  s << ")";
  return s.str();
}

/// Throws TypeError naming `name` unless h is a real number or an array-like of real numbers
/// (integer or floating dtype); runs before any cast, so complex values never lose their
/// imaginary part, and strings, objects, datetimes and bools are never converted.
void require_real(py::handle h, const char* name) {
  py::array raw;
  if (py::isinstance<py::array>(h)) {
    raw = py::reinterpret_borrow<py::array>(h);
  } else {
    raw = py::array::ensure(h);  // np.asarray(h): no cast
    if (!raw) {
      PyErr_Clear();
      return;  // not array-like: the conversion that follows reports it
    }
  }
  const char kind = raw.dtype().kind();
  if (kind == 'i' || kind == 'u' || kind == 'f') return;
  std::string what = py::isinstance<py::array>(h)
                         ? "an array of " + std::string(py::str(raw.dtype()))
                         : std::string(py::str(py::type::handle_of(h).attr("__name__")));
  if (!py::isinstance<py::array>(h) && raw.ndim() > 0) what += " of " + std::string(py::str(raw.dtype()));
  throw py::type_error(std::string(name) + ": expected an array of real numbers (int or float), got " + what);
}

template <typename A>
A as_array(py::handle h, const char* name) {
  if (h.is_none()) throw py::type_error(std::string(name) + ": expected an array of numbers, got None");
  require_real(h, name);
  A a = A::ensure(h);
  if (!a) {
    PyErr_Clear();
    throw py::type_error(std::string(name) + ": expected an array of numbers, got " +
                         std::string(py::str(py::type::handle_of(h).attr("__name__"))));
  }
  return a;
}

void require_finite(const double* p, py::ssize_t count, const char* name, py::ssize_t row_len) {
  for (py::ssize_t i = 0; i < count; ++i)
    if (!std::isfinite(p[i])) {
      std::ostringstream s;
      s << name << ": contains a non-finite value (" << p[i] << ") at ";
      if (row_len > 0) s << "row " << i / row_len << ", column " << i % row_len;
      else s << "index " << i;
      fail(s.str());
    }
}

/// 1-D float64 vector of length n (n < 0: any length), finite.
CArray vector_arg(py::handle h, const char* name, py::ssize_t n) {
  CArray a = as_array<CArray>(h, name);
  if (a.ndim() != 1 || (n >= 0 && a.shape(0) != n)) {
    std::ostringstream s;
    s << name << ": expected shape (" << (n >= 0 ? std::to_string(n) : std::string("n")) << ",), got "
      << shape_str(a);
    fail(s.str());
  }
  require_finite(a.data(), a.size(), name, 0);
  return a;
}

/// Throws naming the first non-finite entry (row, column) of a column-major (rows, cols) array.
void require_finite_matrix(const FArray& a, const char* name) {
  const double* p = a.data();
  for (py::ssize_t j = 0; j < a.shape(1); ++j)
    for (py::ssize_t i = 0; i < a.shape(0); ++i)
      if (!std::isfinite(p[j * a.shape(0) + i])) {
        std::ostringstream s;
        s << name << ": contains a non-finite value (" << p[j * a.shape(0) + i] << ") at row " << i
          << ", column " << j;
        fail(s.str());
      }
}

/// (n, m) float64 matrix in column-major order, finite (unless check_finite is false, for the
/// per-tick calls, which detect non-finite input themselves); n < 0: any number of rows.
FArray fixture_matrix(py::handle h, const char* name, py::ssize_t n, bool check_finite = true) {
  FArray a = as_array<FArray>(h, name);
  if (a.ndim() != 2 || (n >= 0 && a.shape(0) != n)) {
    std::ostringstream s;
    s << name << ": expected shape (" << (n >= 0 ? std::to_string(n) : std::string("n"))
      << ", m), one fixture vector per column, got " << shape_str(a);
    if (a.ndim() == 2 && n >= 0 && a.shape(1) == n) s << " (is it transposed?)";
    fail(s.str());
  }
  if (check_finite) require_finite_matrix(a, name);
  return a;
}

/// (m, cols) float64 rows (points or quaternions), C order, finite.
CArray rows_arg(py::handle h, const char* name, py::ssize_t cols, const char* what) {
  CArray a = as_array<CArray>(h, name);
  if (a.ndim() != 2 || a.shape(1) != cols) {
    std::ostringstream s;
    s << name << ": expected shape (m, " << cols << ") of " << what << ", got " << shape_str(a);
    fail(s.str());
  }
  require_finite(a.data(), a.size(), name, cols);
  return a;
}

Eigen::Map<const Eigen::VectorXd> vmap(const CArray& a) {
  return Eigen::Map<const Eigen::VectorXd>(a.data(), a.shape(0));
}
Eigen::Map<const Eigen::MatrixXd> mmap(const FArray& a) {
  return Eigen::Map<const Eigen::MatrixXd>(a.data(), a.shape(0), a.shape(1));
}

Method method_arg(py::handle h) {
  if (py::isinstance<py::str>(h)) return method_from_string(h.cast<std::string>());
  try {
    return h.cast<Method>();
  } catch (const py::cast_error&) {
    fail("method: expected \"greedy\" or \"cone\", got " +
         std::string(py::str(py::repr(h))));
  }
}

bool is_scalar(py::handle h) {
  if (py::isinstance<py::float_>(h) || py::isinstance<py::int_>(h)) return true;
  if (py::isinstance<py::array>(h)) return py::reinterpret_borrow<py::array>(h).ndim() == 0;
  return py::hasattr(h, "__float__") && !py::hasattr(h, "__len__");
}

double scalar_arg(py::handle h, const char* name) {
  if (py::isinstance<py::bool_>(h)) throw py::type_error(std::string(name) + ": expected a number, got bool");
  require_real(h, name);
  double v;
  try {
    v = py::float_(py::reinterpret_borrow<py::object>(h)).cast<double>();
  } catch (const py::error_already_set&) {
    throw py::type_error(std::string(name) + ": expected a number, got " +
                         std::string(py::str(py::type::handle_of(h).attr("__name__"))));
  }
  return v;
}

/// A finite real number (ValueError naming it otherwise).
double finite_scalar_arg(py::handle h, const char* name) {
  const double v = scalar_arg(h, name);
  if (!std::isfinite(v)) fail(std::string(name) + ": expected a finite number, got " + std::to_string(v));
  return v;
}

/// An integer in [lo, hi] (TypeError for a non-integer, ValueError naming it when out of range);
/// checked before anything is allocated from it.
long long int_arg(py::handle h, const char* name, long long lo, long long hi) {
  if (py::isinstance<py::bool_>(h) || !(py::isinstance<py::int_>(h) || py::hasattr(h, "__index__")))
    throw py::type_error(std::string(name) + ": expected an integer, got " +
                         std::string(py::str(py::type::handle_of(h).attr("__name__"))));
  py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(h.ptr()));
  if (!i) {
    PyErr_Clear();
    throw py::type_error(std::string(name) + ": expected an integer");
  }
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(i.ptr(), &overflow);
  if (overflow || v < lo || v > hi)
    fail(std::string(name) + ": expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
         "], got " + std::string(py::str(i)));
  return v;
}

/// Throws ValueError naming `name` when a result computed from finite input overflowed.
void require_finite_result(const double* p, py::ssize_t count, const char* name) {
  for (py::ssize_t i = 0; i < count; ++i)
    if (!std::isfinite(p[i]))
      fail(std::string(name) + ": values too large: the result overflows (rescale the input)");
}

void check_status(Status st, const char* context) {
  if (st == Status::kOk) return;
  if (st == Status::kNonFinite)  // the inputs were finite: the squared column lengths overflowed
    fail(std::string("delta_star: the squared length of a fixture vector overflows (entries "
                     "above ~1e154); rescale the fixture vectors"));
  fail(std::string(context) + ": " + to_string(st));
}

/// (m, 4) quaternion rows (x, y, z, w), none of them zero.
CArray quat_rows_arg(py::handle h, const char* name) {
  CArray a = rows_arg(h, name, 4, "quaternions (x, y, z, w)");
  const double* p = a.data();
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    if (!(Eigen::Map<const Eigen::Vector4d>(p + 4 * i).norm() > 1e-12))
      fail(std::string(name) + ": the quaternion in row " + std::to_string(i) + " is zero");
  return a;
}

Eigen::Quaterniond quat_arg(py::handle h, const char* name) {
  CArray a = vector_arg(h, name, 4);
  const double* p = a.data();
  Eigen::Quaterniond q(p[3], p[0], p[1], p[2]);
  const double norm = q.coeffs().norm();
  if (!(norm > 1e-12)) fail(std::string(name) + ": the quaternion (x, y, z, w) must be non-zero");
  return q;
}

py::array_t<double> quat_out(const Eigen::Quaterniond& q) {
  py::array_t<double> out(4);
  auto* o = out.mutable_data();
  o[0] = q.x();
  o[1] = q.y();
  o[2] = q.z();
  o[3] = q.w();
  return out;
}

py::array_t<double> vec_out(const Eigen::Ref<const Eigen::VectorXd>& v) {
  py::array_t<double> out(v.size());
  Eigen::Map<Eigen::VectorXd>(out.mutable_data(), v.size()) = v;
  return out;
}

py::array_t<double> mat6_out(Index m) {
  return py::array_t<double, py::array::f_style>({py::ssize_t(6), py::ssize_t(m)});
}

std::vector<int> head(const std::vector<int>& v, int k) {
  return std::vector<int>(v.begin(), v.begin() + k);
}

// ---- PositiveSpanFixture ----------------------------------------------------------------------

PositiveSpanFixture make_fixture(py::handle n_arg, py::handle c_tau, py::handle method, py::handle capacity_arg) {
  const Method meth = method_arg(method);
  const int n = static_cast<int>(int_arg(n_arg, "n", 1, kMaxDimension));
  const int capacity = static_cast<int>(int_arg(capacity_arg, "capacity", 0, kMaxCapacity));
  if (is_scalar(c_tau)) return PositiveSpanFixture(n, scalar_arg(c_tau, "c_tau"), meth, capacity);
  CArray c = as_array<CArray>(c_tau, "c_tau");
  if (c.ndim() != 1 || c.shape(0) != n)
    fail("c_tau: expected a scalar or shape (" + std::to_string(n) + ",), got " + shape_str(c));
  return PositiveSpanFixture(n, Eigen::VectorXd(vmap(c)), meth, capacity);
}

void set_fixture_c_tau(PositiveSpanFixture& f, py::handle c_tau) {
  if (is_scalar(c_tau)) {
    f.set_c_tau(scalar_arg(c_tau, "c_tau"));
    return;
  }
  CArray c = as_array<CArray>(c_tau, "c_tau");
  if (c.ndim() != 1 || c.shape(0) != f.n())
    fail("c_tau: expected a scalar or shape (" + std::to_string(f.n()) + ",), got " + shape_str(c));
  f.set_c_tau(Eigen::VectorXd(vmap(c)));
}

FArray checked_delta(PositiveSpanFixture& f, py::handle delta_star) {
  FArray d = fixture_matrix(delta_star, "delta_star", f.n(), false);
  if (d.shape(1) > f.capacity())
    fail("delta_star: " + std::to_string(d.shape(1)) +
         " fixture vectors exceed the capacity " + std::to_string(f.capacity()) +
         " given at construction");
  return d;
}

py::array_t<double> fixture_filter(PositiveSpanFixture& f, py::handle phi, py::handle delta_star) {
  CArray p = vector_arg(phi, "phi", f.n());
  FArray d = checked_delta(f, delta_star);
  py::array_t<double> out(f.n());
  Eigen::Map<Eigen::VectorXd> v(out.mutable_data(), f.n());
  Status st;
  {
    py::gil_scoped_release release;
    st = f.filter(vmap(p), mmap(d), v);
  }
  if (st == Status::kNonFinite) require_finite_matrix(d, "delta_star");  // names the entry
  check_status(st, "filter");
  return out;
}

py::array_t<double> fixture_filter_batch(PositiveSpanFixture& f, py::handle phis,
                                         py::handle delta_star) {
  CArray p = as_array<CArray>(phis, "phis");
  const int n = f.n();
  if (p.ndim() != 2 || p.shape(1) != n)
    fail("phis: expected shape (N, " + std::to_string(n) + "), one command per row, got " +
         shape_str(p));
  require_finite(p.data(), p.size(), "phis", n);
  FArray d = checked_delta(f, delta_star);
  const py::ssize_t count = p.shape(0);
  py::array_t<double> out({count, py::ssize_t(n)});
  const double* in = p.data();
  double* o = out.mutable_data();
  Status st = Status::kOk;
  {
    py::gil_scoped_release release;
    const auto dm = mmap(d);
    for (py::ssize_t i = 0; i < count && st == Status::kOk; ++i) {
      Eigen::Map<Eigen::VectorXd> v(o + i * n, n);
      st = f.filter(Eigen::Map<const Eigen::VectorXd>(in + i * n, n), dm, v);
    }
  }
  if (st == Status::kNonFinite) require_finite_matrix(d, "delta_star");
  check_status(st, "filter_batch");
  return out;
}

// ---- one-shot functions -----------------------------------------------------------------------

struct OneShot {
  CArray phi;
  FArray delta;
  int n;
  int m;
};

OneShot one_shot_args(py::handle delta_star, py::handle phi) {
  CArray p = vector_arg(phi, "phi", -1);
  const auto n = static_cast<int>(p.shape(0));
  if (n < 1) fail("phi: expected a non-empty vector, got shape (0,)");
  if (n > kMaxDimension)
    fail("phi: expected at most " + std::to_string(kMaxDimension) + " entries, got shape " + shape_str(p));
  FArray d = fixture_matrix(delta_star, "delta_star", n);
  if (d.shape(1) > kMaxCapacity)
    fail("delta_star: expected at most " + std::to_string(kMaxCapacity) + " fixture vectors (columns), got " +
         shape_str(d));
  return {p, d, n, static_cast<int>(d.shape(1))};
}

py::array_t<double> project_py(py::handle delta_star, py::handle phi, py::handle method) {
  const Method meth = method_arg(method);
  OneShot a = one_shot_args(delta_star, phi);
  Eigen::VectorXd pd(a.n);
  Status st;
  if (meth == Method::kCone) {
    ConeProjector c(a.n, a.m);
    st = c.project(vmap(a.phi), mmap(a.delta), pd);
  } else {
    GreedySelector g(a.n, a.m);
    st = g.select(vmap(a.phi), mmap(a.delta), pd);
  }
  check_status(st, "project");
  return vec_out(pd);
}

}  // namespace

void bind_core(py::module_& m) {
  py::enum_<Status>(m, "Status", "Outcome of a per-tick call")
      .value("OK", Status::kOk)
      .value("NON_FINITE", Status::kNonFinite)
      .value("BAD_SHAPE", Status::kBadShape)
      .value("OVER_CAPACITY", Status::kOverCapacity)
      .value("RANK_DEFICIENT", Status::kRankDeficient);
  py::enum_<Method>(m, "Method", "Projection onto the positive span: greedy (paper) or cone (exact)")
      .value("GREEDY", Method::kGreedy)
      .value("CONE", Method::kCone);

  py::class_<PositiveSpanFixture>(m, "PositiveSpanFixture", R"doc(
Positive-Span Virtual Fixture (paper eq. 2): v = φ_Δ + c_τ ⊙ (φ − φ_Δ).

PositiveSpanFixture(n, c_tau, method="greedy", capacity=64)
    n        command dimension (6 for twists [vx vy vz wx wy wz])
    c_tau    residual attenuation, scalar or (n,), each in [0, 1]
    method   "greedy" (paper eqs. 6-11) or "cone" (exact projection, NNLS)
    capacity largest number m of fixture vectors per call
)doc")
      .def(py::init(&make_fixture), py::arg("n"), py::arg("c_tau"), py::arg("method") = "greedy",
           py::arg("capacity") = 64)
      .def("filter", &fixture_filter, py::arg("phi"), py::arg("delta_star"),
           "filter(phi (n,), delta_star (n, m)) -> v (n,): the filtered command, same units as phi")
      .def("filter_batch", &fixture_filter_batch, py::arg("phis"), py::arg("delta_star"),
           "filter_batch(phis (N, n), delta_star (n, m)) -> (N, n): filter() of every row against "
           "the same fixture vectors, with the GIL released")
      .def_property("c_tau", [](const PositiveSpanFixture& f) { return vec_out(f.c_tau()); },
                    &set_fixture_c_tau, "residual attenuation (n,), each in [0, 1]")
      .def_property_readonly("n", &PositiveSpanFixture::n)
      .def_property_readonly("capacity", &PositiveSpanFixture::capacity)
      .def_property_readonly("method", [](const PositiveSpanFixture& f) { return std::string(to_string(f.method())); })
      .def_property_readonly("last_projection", [](const PositiveSpanFixture& f) { return vec_out(f.last_projection()); },
                             "φ_Δ of the last filter() call (n,)")
      .def_property_readonly("last_picked", [](PositiveSpanFixture& f) {
            if (f.method() == Method::kGreedy) return head(f.greedy().picked(), f.greedy().num_picked());
            return head(f.cone().active(), f.cone().num_active());
          }, "columns used by the last filter(): greedy picks in pick order, or the cone's columns with λ > 0")
      .def_property_readonly("last_lambda", [](PositiveSpanFixture& f) {
            if (f.method() != Method::kCone) return vec_out(Eigen::VectorXd());
            return vec_out(f.cone().lambda().head(f.cone().num_columns()));
          }, "cone method: coefficients λ (m,) ≥ 0 of the last filter(), φ_Δ = δ*λ; empty for greedy or after an error")
      .def("__repr__", [](const PositiveSpanFixture& f) {
        return "PositiveSpanFixture(n=" + std::to_string(f.n()) + ", method=\"" +
               to_string(f.method()) + "\", capacity=" + std::to_string(f.capacity()) + ")";
      });

  m.def("pos_vectors", [](py::handle delta_star, py::handle phi) {
        OneShot a = one_shot_args(delta_star, phi);
        GreedySelector g(a.n, a.m);
        Eigen::VectorXd pd(a.n);
        check_status(g.select(vmap(a.phi), mmap(a.delta), pd), "pos_vectors");
        return head(g.picked(), g.num_picked());
      }, py::arg("delta_star"), py::arg("phi"),
      "pos_vectors(delta_star (n, m), phi (n,)) -> list[int]: greedy picks (paper eqs. 6-11), in pick order");
  m.def("project", &project_py, py::arg("delta_star"), py::arg("phi"), py::arg("method") = "greedy",
        "project(delta_star (n, m), phi (n,), method) -> phi_delta (n,)");
  m.def("cone_project", [](py::handle delta_star, py::handle phi) {
        OneShot a = one_shot_args(delta_star, phi);
        ConeProjector c(a.n, a.m);
        Eigen::VectorXd pd(a.n);
        check_status(c.project(vmap(a.phi), mmap(a.delta), pd), "cone_project");
        return py::make_tuple(vec_out(pd), vec_out(c.lambda().head(a.m)), c.iterations());
      }, py::arg("delta_star"), py::arg("phi"),
      "cone_project(delta_star (n, m), phi (n,)) -> (phi_delta (n,), lambda (m,), iterations)");

  // ---- LinearFixture -----------------------------------------------------------------------------
  py::class_<LinearFixture>(m, "LinearFixture", R"doc(
Line/plane virtual fixture (Bettini et al., paper eq. 1): v = c (f_δ + c_τ ⊙ f_τ), f_δ = D_δ f.

LinearFixture(delta (n, k), c_tau, c=1.0) with 0 < k < n and full column rank.
)doc")
      .def(py::init([](py::handle delta, py::handle c_tau, py::handle c_arg) {
             const double c = scalar_arg(c_arg, "c");
             FArray d = fixture_matrix(delta, "delta", -1);
             Eigen::MatrixXd dm = mmap(d);
             if (is_scalar(c_tau)) return LinearFixture(dm, scalar_arg(c_tau, "c_tau"), c);
             CArray ct = as_array<CArray>(c_tau, "c_tau");
             if (ct.ndim() != 1 || ct.shape(0) != d.shape(0))
               fail("c_tau: expected a scalar or shape (" + std::to_string(d.shape(0)) + ",), got " + shape_str(ct));
             return LinearFixture(dm, Eigen::VectorXd(vmap(ct)), c);
           }),
           py::arg("delta"), py::arg("c_tau"), py::arg("c") = 1.0)
      .def("filter", [](LinearFixture& f, py::handle x) {
             CArray a = vector_arg(x, "f", f.n());
             Eigen::VectorXd v(f.n());
             check_status(f.filter(vmap(a), v), "filter");
             return vec_out(v);
           }, py::arg("f"), "filter(f (n,)) -> v (n,)")
      .def("set_delta", [](LinearFixture& f, py::handle delta) {
             FArray d = fixture_matrix(delta, "delta", f.n());
             if (d.shape(1) != f.k())
               fail("delta: expected shape (" + std::to_string(f.n()) + ", " + std::to_string(f.k()) + "), got " + shape_str(d));
             if (f.set_delta(mmap(d)) != Status::kOk) fail("delta: the fixture matrix is rank deficient");
           }, py::arg("delta"))
      .def_property_readonly("projector", [](const LinearFixture& f) { return Eigen::MatrixXd(f.projector()); }, "D_δ (n, n)")
      .def_property_readonly("basis", [](const LinearFixture& f) { return Eigen::MatrixXd(f.basis()); }, "orthonormal basis of span(δ) (n, k)")
      .def_property_readonly("c_tau", [](const LinearFixture& f) { return vec_out(f.c_tau()); })
      .def_property_readonly("c", &LinearFixture::c)
      .def_property_readonly("n", &LinearFixture::n)
      .def_property_readonly("k", &LinearFixture::k);

  // ---- rotations ---------------------------------------------------------------------------------
  m.def("rotation_log", [](py::handle q) { return Eigen::Vector3d(rotation_log(quat_arg(q, "q"))); },
        py::arg("q"), "rotation vector (3,) rad of a quaternion (x, y, z, w)");
  m.def("rotation_exp", [](py::handle r) {
        CArray a = vector_arg(r, "r", 3);
        const Eigen::Quaterniond out = rotation_exp(Eigen::Vector3d(vmap(a)));
        require_finite_result(out.coeffs().data(), 4, "r");
        return quat_out(out);
      }, py::arg("r"), "quaternion (x, y, z, w) of a rotation vector (3,) rad");
  m.def("orientation_error", [](py::handle qt, py::handle q) {
        return Eigen::Vector3d(orientation_error(quat_arg(qt, "q_target"), quat_arg(q, "q")));
      }, py::arg("q_target"), py::arg("q"), "log(q_target ⊗ q⁻¹) (3,) rad, world frame");
  m.def("rotation_angle", [](py::handle a, py::handle b) {
        return rotation_angle(quat_arg(a, "q1"), quat_arg(b, "q2"));
      }, py::arg("q1"), py::arg("q2"), "total angle (rad, [0, π]) between two orientations");
  m.def("integrate_world", [](py::handle q, py::handle omega, py::handle dt_arg) {
        CArray w = vector_arg(omega, "omega", 3);
        const double dt = scalar_arg(dt_arg, "dt");
        if (!std::isfinite(dt)) fail("dt: expected a finite time step (s), got " + std::to_string(dt));
        const Eigen::Quaterniond out = integrate_world(quat_arg(q, "q"), Eigen::Vector3d(vmap(w)), dt);
        require_finite_result(out.coeffs().data(), 4, "omega");   // ω dt beyond the float range
        return quat_out(out);
      }, py::arg("q"), py::arg("omega"), py::arg("dt"), "exp(ω dt) ⊗ q, normalised (x, y, z, w)");

  // ---- fixture generators ------------------------------------------------------------------------
  m.def("toward_points", [](py::handle points, py::handle p) {
        CArray pts = rows_arg(points, "points", 3, "positions");
        CArray pp = vector_arg(p, "p", 3);
        const Index mm = pts.shape(0);
        auto out = mat6_out(mm);
        Eigen::Map<Eigen::MatrixXd> o(out.mutable_data(), 6, mm);
        check_status(fixtures::toward_points(Eigen::Map<const Eigen::Matrix3Xd>(pts.data(), 3, mm),
                                             Eigen::Vector3d(vmap(pp)), o), "toward_points");
        require_finite_result(out.data(), out.size(), "points");
        return out;
      }, py::arg("points"), py::arg("p"));
  m.def("toward_orientations", [](py::handle quats, py::handle q) {
        CArray qs = quat_rows_arg(quats, "quats");
        const Index mm = qs.shape(0);
        auto out = mat6_out(mm);
        Eigen::Map<Eigen::MatrixXd> o(out.mutable_data(), 6, mm);
        check_status(fixtures::toward_orientations(Eigen::Map<const Eigen::Matrix4Xd>(qs.data(), 4, mm),
                                                   quat_arg(q, "q"), o), "toward_orientations");
        return out;
      }, py::arg("quats"), py::arg("q"));
  m.def("toward_poses", [](py::handle points, py::handle quats, py::handle p, py::handle q, py::handle rot_scale_arg) {
        const double rot_scale = scalar_arg(rot_scale_arg, "rot_scale");
        CArray pts = rows_arg(points, "points", 3, "positions");
        CArray qs = quat_rows_arg(quats, "quats");
        if (pts.shape(0) != qs.shape(0))
          fail("quats: expected one quaternion per point (" + std::to_string(pts.shape(0)) + "), got " + shape_str(qs));
        if (!std::isfinite(rot_scale) || rot_scale < 0.0)
          fail("rot_scale: expected a finite value >= 0, got " + std::to_string(rot_scale));
        CArray pp = vector_arg(p, "p", 3);
        const Index mm = pts.shape(0);
        auto out = mat6_out(mm);
        Eigen::Map<Eigen::MatrixXd> o(out.mutable_data(), 6, mm);
        check_status(fixtures::toward_poses(Eigen::Map<const Eigen::Matrix3Xd>(pts.data(), 3, mm),
                                            Eigen::Map<const Eigen::Matrix4Xd>(qs.data(), 4, mm),
                                            Eigen::Vector3d(vmap(pp)), quat_arg(q, "q"), rot_scale, o),
                     "toward_poses");
        if (!o.topRows<3>().allFinite()) require_finite_result(o.data(), o.size(), "points");
        require_finite_result(o.data(), o.size(), "rot_scale");
        return out;
      }, py::arg("points"), py::arg("quats"), py::arg("p"), py::arg("q"), py::arg("rot_scale") = 1.0);
  m.def("proximal_subset", [](py::handle points, py::handle p, py::handle cm_arg) {
        const double cm_per_unit = scalar_arg(cm_arg, "cm_per_unit");
        CArray pts = rows_arg(points, "points", 3, "positions");
        CArray pp = vector_arg(p, "p", 3);
        if (!(std::isfinite(cm_per_unit) && cm_per_unit > 0.0))
          fail("cm_per_unit: expected a finite value > 0, got " + std::to_string(cm_per_unit));
        if (pts.shape(0) == 0) fail("points: expected at least one target, got shape (0, 3)");
        const auto mm = static_cast<int>(pts.shape(0));
        fixtures::ProximalSelector sel(mm);
        const int k = sel.select(Eigen::Map<const Eigen::Matrix3Xd>(pts.data(), 3, mm),
                                 Eigen::Vector3d(vmap(pp)), cm_per_unit);
        py::array_t<long long> out(k);
        for (int i = 0; i < k; ++i) out.mutable_data()[i] = sel.indices()[static_cast<size_t>(i)];
        return out;
      }, py::arg("points"), py::arg("p"), py::arg("cm_per_unit") = 100.0);

  py::class_<fixtures::PathFollower>(m, "PathFollower", R"doc(
Path following (paper Fig. 3): fixture vectors toward the nearest point of a polyline and toward
points `spacing` (m, arc length) ahead of it (and behind, for bidirectional following).

PathFollower(path (K, 3), spacing, ahead=3, behind=0); .generate(p (3,)) -> (6, 1 + ahead + behind)
)doc")
      .def(py::init([](py::handle path, py::handle spacing_arg, py::handle ahead_arg, py::handle behind_arg) {
             CArray pts = rows_arg(path, "path", 3, "polyline vertices");
             const double spacing = scalar_arg(spacing_arg, "spacing");
             const int ahead = static_cast<int>(int_arg(ahead_arg, "ahead", 0, kMaxCapacity));
             const int behind = static_cast<int>(int_arg(behind_arg, "behind", 0, kMaxCapacity));
             return fixtures::PathFollower(
                 Eigen::Matrix3Xd(Eigen::Map<const Eigen::Matrix3Xd>(pts.data(), 3, pts.shape(0))),
                 spacing, ahead, behind);
           }),
           py::arg("path"), py::arg("spacing"), py::arg("ahead") = 3, py::arg("behind") = 0)
      .def("generate", [](fixtures::PathFollower& f, py::handle p) {
             CArray pp = vector_arg(p, "p", 3);
             auto out = mat6_out(f.columns());
             Eigen::Map<Eigen::MatrixXd> o(out.mutable_data(), 6, f.columns());
             check_status(f.generate(Eigen::Vector3d(vmap(pp)), o), "generate");
             require_finite_result(out.data(), out.size(), "p");
             return out;
           }, py::arg("p"))
      .def("point_at", [](const fixtures::PathFollower& f, py::handle s_arg) {
             const double s = scalar_arg(s_arg, "s");
             if (!std::isfinite(s)) fail("s: expected a finite arc length (m), got " + std::to_string(s));
             const Eigen::Vector3d x = f.point_at(s);
             require_finite_result(x.data(), 3, "s");
             return x;
           }, py::arg("s"))
      .def("nearest_arc_length", [](const fixtures::PathFollower& f, py::handle p) {
             CArray pp = vector_arg(p, "p", 3);
             const double s = f.nearest_arc_length(Eigen::Vector3d(vmap(pp)));
             require_finite_result(&s, 1, "p");
             return s;
           }, py::arg("p"))
      .def_property_readonly("columns", &fixtures::PathFollower::columns)
      .def_property_readonly("length", &fixtures::PathFollower::length)
      .def_property_readonly("spacing", &fixtures::PathFollower::spacing);
}

}  // namespace psvf::bindings
