// Bindings of the grasp-manifold simulation (psvf/grasp/grasp_sim.hpp): psvf._core.grasp_run / grasp_sweep.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "psvf/grasp/grasp_sim.hpp"

namespace py = pybind11;

namespace psvf::bindings {
namespace {

using CArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::string shape_of(const CArray& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// (m, k) C-ordered array -> k × m column-major matrix (same memory layout, copied)
Eigen::MatrixXd columns(const CArray& a, py::ssize_t k, const char* name) {
  if (a.ndim() != 2 || a.shape(1) != k)
    throw py::value_error(std::string(name) + ": expected shape (m, " + std::to_string(k) + "), got " + shape_of(a));
  return Eigen::Map<const Eigen::MatrixXd>(a.data(), k, a.shape(0));
}

Eigen::Vector3d vec3(const CArray& a, const char* name) {
  if (a.ndim() != 1 || a.shape(0) != 3)
    throw py::value_error(std::string(name) + ": expected shape (3,), got " + shape_of(a));
  const Eigen::Vector3d v(a.data()[0], a.data()[1], a.data()[2]);
  if (!v.allFinite()) throw py::value_error(std::string(name) + ": must be finite (got NaN or infinity)");
  return v;
}

void check_finite(const Eigen::MatrixXd& m, const char* name) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      if (!std::isfinite(m(r, c)))
        throw py::value_error(std::string(name) + ": non-finite value at row " + std::to_string(c) + ", column " +
                              std::to_string(r));
}

Eigen::Quaterniond quat(const CArray& a, const char* name) {
  if (a.ndim() != 1 || a.shape(0) != 4)
    throw py::value_error(std::string(name) + ": expected shape (4,) (x, y, z, w), got " + shape_of(a));
  const double* d = a.data();
  Eigen::Quaterniond q(d[3], d[0], d[1], d[2]);
  if (!q.coeffs().allFinite() || q.norm() < 1e-9)
    throw py::value_error(std::string(name) + ": must be a finite non-zero quaternion");
  return q.normalized();
}

grasp::GraspSimParams make_params(double step_size, double rot_scale, double position_tolerance,
                                  double orientation_tolerance, double cm_per_unit, int max_steps) {
  grasp::GraspSimParams p;
  p.step_size = step_size;
  p.rot_scale = rot_scale;
  p.position_tolerance = position_tolerance;
  p.orientation_tolerance = orientation_tolerance;
  p.cm_per_unit = cm_per_unit;
  p.max_steps = max_steps;
  p.validate();
  return p;
}

py::dict result_dict(const grasp::GraspRunResult& r) {
  py::dict d;
  d["steps"] = r.steps >= 0 ? py::object(py::int_(r.steps)) : py::object(py::none());
  d["target"] = r.target;
  d["status"] = std::string(to_string(r.status));
  d["position"] = Eigen::Vector3d(r.position);
  d["quaternion"] = Eigen::Vector4d(r.orientation.coeffs());
  return d;
}

}  // namespace

void bind_grasp(py::module_& m) {
  m.def(
      "grasp_run",
      [](const CArray& positions, const CArray& quats, const CArray& p0, const CArray& q0, const CArray& commands,
         double c_tau, const std::string& method, double step_size, double rot_scale, double position_tolerance,
         double orientation_tolerance, double cm_per_unit, int max_steps, bool record) {
        const Eigen::Matrix3Xd pos = columns(positions, 3, "positions");
        const Eigen::Matrix4Xd q = columns(quats, 4, "quats");
        const Eigen::MatrixXd cmd = columns(commands, 6, "commands");
        check_finite(cmd, "commands");
        const auto params = make_params(step_size, rot_scale, position_tolerance, orientation_tolerance, cm_per_unit,
                                        max_steps);
        grasp::GraspSimulator sim(pos, q, params, method_from_string(method), c_tau);
        const Eigen::Vector3d start = vec3(p0, "p0");
        const Eigen::Quaterniond qstart = quat(q0, "q0");
        const Eigen::Index n = std::min<Eigen::Index>(cmd.cols(), max_steps);
        Eigen::MatrixXd traj = Eigen::MatrixXd::Constant(7, record ? n + 1 : 0, std::nan(""));
        const std::vector<int> first(sim.proximal(start));
        grasp::GraspRunResult r;
        {
          py::gil_scoped_release release;
          r = sim.run(start, qstart, cmd, record ? &traj : nullptr);
        }
        py::dict d = result_dict(r);
        d["first_subset"] = first;
        if (record) {
          const Eigen::Index used = r.steps >= 0 ? r.steps + 1 : n + 1;
          d["trajectory"] = Eigen::MatrixXd(traj.leftCols(used).transpose());
        }
        return d;
      },
      py::arg("positions"), py::arg("quats"), py::arg("p0"), py::arg("q0"), py::arg("commands"), py::arg("c_tau"),
      py::arg("method") = "greedy", py::arg("step_size") = 0.0005, py::arg("rot_scale") = 0.1,
      py::arg("position_tolerance") = 0.01, py::arg("orientation_tolerance") = 0.1, py::arg("cm_per_unit") = 100.0,
      py::arg("max_steps") = 10000, py::arg("record") = false,
      R"doc(One grasp-manifold run (paper III-C): palm pose from (p0, q0) driven by commands (N, 6) through the
PSVF toward the ⌊d/3⌋ most proximal of the grasp poses (positions (m, 3) m, quats (m, 4) xyzw).
Returns a dict: steps (int, or None if not converged within max_steps), target, status, position (3,),
quaternion (4,) xyzw, first_subset (indices picked at the start pose, nearest first) and, with
record=True, trajectory (steps+1, 7) of [x y z qx qy qz qw].)doc");

  m.def(
      "grasp_sweep",
      [](const CArray& positions, const CArray& quats, const CArray& p0, const CArray& q0, const CArray& commands,
         const std::vector<double>& c_taus, const std::vector<std::string>& methods, double step_size,
         double rot_scale, double position_tolerance, double orientation_tolerance, double cm_per_unit,
         int max_steps, int threads) {
        const Eigen::Matrix3Xd pos = columns(positions, 3, "positions");
        const Eigen::Matrix4Xd q = columns(quats, 4, "quats");
        if (commands.ndim() != 3 || commands.shape(2) != 6)
          throw py::value_error("commands: expected shape (seeds, steps, 6), got " + shape_of(commands));
        std::vector<Method> ms;
        for (const auto& s : methods) ms.push_back(method_from_string(s));
        const auto params = make_params(step_size, rot_scale, position_tolerance, orientation_tolerance, cm_per_unit,
                                        max_steps);
        const Eigen::Vector3d start = vec3(p0, "p0");
        const Eigen::Quaterniond qstart = quat(q0, "q0");
        const int seeds = static_cast<int>(commands.shape(0)), steps = static_cast<int>(commands.shape(1));
        std::vector<grasp::GraspRunResult> res;
        {
          py::gil_scoped_release release;
          res = grasp::run_sweep(pos, q, params, start, qstart, commands.data(), seeds, steps, c_taus, ms, threads);
        }
        for (std::size_t i = 0; i < res.size(); ++i) {
          if (res[i].status != Status::kOk) {  // never silently reported as "not converged"
            const std::size_t n_s = static_cast<std::size_t>(seeds), n_c = c_taus.size();
            throw std::runtime_error("grasp_sweep: run (method " + methods[i / (n_s * n_c)] + ", c_tau " +
                                     std::to_string(c_taus[(i / n_s) % n_c]) + ", seed index " +
                                     std::to_string(i % n_s) + ") stopped with status '" + to_string(res[i].status) +
                                     "'");
          }
        }
        py::array_t<int> out_steps({static_cast<py::ssize_t>(ms.size()), static_cast<py::ssize_t>(c_taus.size()),
                                    static_cast<py::ssize_t>(seeds)});
        py::array_t<int> out_target(out_steps.request().shape);
        auto s = out_steps.mutable_data();
        auto t = out_target.mutable_data();
        for (std::size_t i = 0; i < res.size(); ++i) {
          s[i] = res[i].steps;
          t[i] = res[i].target;
        }
        return py::make_tuple(out_steps, out_target);
      },
      py::arg("positions"), py::arg("quats"), py::arg("p0"), py::arg("q0"), py::arg("commands"), py::arg("c_taus"),
      py::arg("methods"), py::arg("step_size") = 0.0005, py::arg("rot_scale") = 0.1,
      py::arg("position_tolerance") = 0.01, py::arg("orientation_tolerance") = 0.1, py::arg("cm_per_unit") = 100.0,
      py::arg("max_steps") = 10000, py::arg("threads") = 0,
      R"doc(The whole sweep, every (method, c_tau, seed) run on `threads` threads (0: all cores) with the GIL
released. commands (seeds, steps, 6). Returns (steps, target), int arrays (methods, c_taus, seeds);
steps is -1 where a run did not converge within max_steps.)doc");
}

}  // namespace psvf::bindings
