// Bindings of the in-process experiment pipeline (psvf_sim): psvf._core.TeleopPipeline.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "bindings.hpp"
#include "psvf/sim/palm_plant.hpp"
#include "psvf/sim/teleop_pipeline.hpp"
#include "psvf/assist/assist_law.hpp"
#include "psvf/intent/goal_posterior.hpp"

namespace py = pybind11;

namespace psvf::bindings {
intent::GoalSet goal_set(const std::vector<Eigen::MatrixXd>& positions, const std::vector<Eigen::MatrixXd>& quats);  // intent.cpp
namespace {
using Vec6 = Eigen::Matrix<double, 6, 1>;

Eigen::Quaterniond quat_from_xyzw(const Eigen::Vector4d& q, const char* name) {
  if (!q.allFinite() || q.norm() < 1e-12) {
    throw std::invalid_argument(std::string(name) + " must be a finite non-zero quaternion (x, y, z, w)");
  }
  return Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized();
}

Eigen::Vector4d xyzw(const Eigen::Quaterniond& q) { return q.coeffs(); }

// (m, k) row-per-item array -> k × m matrix, checking the column count.
template <int K>
Eigen::Matrix<double, K, Eigen::Dynamic> columns(const Eigen::MatrixXd& a, const char* name) {
  if (a.size() == 0) return Eigen::Matrix<double, K, Eigen::Dynamic>(K, 0);
  if (a.cols() != K) {
    throw std::invalid_argument(std::string(name) + " must have shape (m, " + std::to_string(K) + "), got (" +
                                std::to_string(a.rows()) + ", " + std::to_string(a.cols()) + ")");
  }
  return a.transpose();
}
}  // namespace

void bind_sim(py::module_& m) {
  using psvf::sim::TeleopPipeline;
  py::class_<TeleopPipeline>(m, "TeleopPipeline",
                             "In-process shared-control pipeline of the grasping experiment: input u -> phi = M u -> "
                             "PSVF with delta* = [delta*_t delta*_r] rebuilt from the palm pose each input period -> "
                             "palm twist -> plant, on a simulated clock (see psvf.sim).")
      .def(py::init([](const std::string& plant, const Eigen::Matrix<double, 6, 6>& input_map, double input_period,
                       int control_rate, const std::string& method, int capacity) {
             return new TeleopPipeline(psvf::sim::make_plant(plant), input_map, input_period, control_rate,
                                       psvf::method_from_string(method), capacity);
           }),
           py::arg("plant"), py::arg("input_map"), py::arg("input_period") = 0.03, py::arg("control_rate") = 500,
           py::arg("method") = "greedy", py::arg("capacity") = 64,
           "plant: 'kinematic' or 'wam'; input_map (6, 6): u -> twist [m/s, rad/s]; input_period [s]; control_rate [Hz]")
      .def_static("plants", []() {
        std::vector<std::string> out;
        std::string s = psvf::sim::plant_names();
        size_t start = 0;
        while (start <= s.size()) {
          size_t end = s.find(',', start);
          if (end == std::string::npos) end = s.size();
          out.push_back(s.substr(start, end - start));
          start = end + 1;
        }
        return out;
      }, "names of the plants this build offers")
      .def(
          "begin_trial",
          [](TeleopPipeline& self, const Eigen::Vector3d& start_p, const Eigen::Vector4d& start_q,
             const Eigen::Vector3d& target_p, const Eigen::Vector4d& target_q, const Eigen::MatrixXd& points,
             const Eigen::MatrixXd& quats, py::object c_tau, double timeout, double region_radius,
             double region_angle) {
            Vec6 c;
            try {
              c.setConstant(c_tau.cast<double>());
            } catch (const py::cast_error&) {
              c = c_tau.cast<Vec6>();
            }
            return self.begin_trial(start_p, quat_from_xyzw(start_q, "start_quat"), target_p,
                                    quat_from_xyzw(target_q, "target_quat"), columns<3>(points, "boundary_points"),
                                    columns<4>(quats, "boundary_quats"), c, timeout, region_radius, region_angle);
          },
          py::arg("start_position"), py::arg("start_quat"), py::arg("target_position"), py::arg("target_quat"),
          py::arg("boundary_points"), py::arg("boundary_quats"), py::arg("c_tau"), py::arg("timeout"),
          py::arg("region_radius"), py::arg("region_angle"),
          "Moves the robot to the start pose and sets the trial's targets; boundary_points (m_t, 3) [m], "
          "boundary_quats (m_r, 4) xyzw, c_tau scalar or (6,), timeout [s], region radius [m] and angle [rad]. "
          "Returns False if the start pose cannot be reached.")
      .def(
          "begin_assisted_trial",
          [](TeleopPipeline& self, const Eigen::Vector3d& start_p, const Eigen::Vector4d& start_q,
             std::shared_ptr<assist::AssistLaw> law, std::shared_ptr<intent::GoalPosterior> posterior,
             const std::vector<Eigen::MatrixXd>& success_positions, const std::vector<Eigen::MatrixXd>& success_quats,
             const Eigen::VectorXd& success_radius, const Eigen::VectorXd& success_angle, double timeout) {
            return self.begin_assisted_trial(start_p, quat_from_xyzw(start_q, "start_quat"), std::move(law),
                                             std::move(posterior), goal_set(success_positions, success_quats),
                                             success_radius, success_angle, timeout);
          },
          py::arg("start_position"), py::arg("start_quat"), py::arg("law"), py::arg("posterior"),
          py::arg("success_positions"), py::arg("success_quats"), py::arg("success_radius"), py::arg("success_angle"),
          py::arg("timeout"),
          "Starts a trial over a scene's goals with an assistance law (psvf.sim.ScenePipeline wraps it).")
      .def_property_readonly("reached_goal", &TeleopPipeline::reached_goal,
                             "goal reached at success in an assisted trial, else -1")
      .def_property_readonly("law_alpha", [](const TeleopPipeline& s) { return s.law() ? s.law()->diagnostics().alpha : -1.0; })
      .def_property_readonly("law_c_tau", [](const TeleopPipeline& s) { return s.law() ? s.law()->diagnostics().c_tau : -1.0; })
      .def(
          "step", [](TeleopPipeline& self, const Vec6& u) { return static_cast<int>(self.step(u)); }, py::arg("u"),
          "One input period with input u (6,); returns the state (0 running, 1 success, 2 timeout).")
      .def("inside",
           [](const TeleopPipeline& self, const Eigen::Vector3d& p, const Eigen::Vector4d& q) {
             return self.inside(p, quat_from_xyzw(q, "quat"));
           },
           py::arg("position"), py::arg("quat"), "whether the pose is in the current target region")
      .def_property_readonly("state", [](const TeleopPipeline& s) { return static_cast<int>(s.state()); })
      .def_property_readonly("time", &TeleopPipeline::time, "time since the trial start [s]")
      .def_property_readonly("success_time", &TeleopPipeline::success_time, "[s], NaN without success")
      .def_property_readonly("phi", [](const TeleopPipeline& s) { return Vec6(s.phi()); })
      .def_property_readonly("v", [](const TeleopPipeline& s) { return Vec6(s.v()); })
      .def_property_readonly("last_status", [](const TeleopPipeline& s) { return std::string(to_string(s.last_status())); })
      .def_property_readonly("delta_star", [](const TeleopPipeline& s) { return Eigen::MatrixXd(s.delta_star()); })
      .def_property_readonly("position", [](const TeleopPipeline& s) { return Eigen::Vector3d(s.plant().position()); })
      .def_property_readonly("quat", [](const TeleopPipeline& s) { return xyzw(s.plant().orientation()); })
      .def_property_readonly("joint_positions", [](const TeleopPipeline& s) { return Eigen::VectorXd(s.plant().joint_positions()); })
      .def_property_readonly("joint_velocities", [](const TeleopPipeline& s) { return Eigen::VectorXd(s.plant().joint_velocities()); })
      .def_property_readonly("ticks_per_input", &TeleopPipeline::ticks_per_input)
      .def_property_readonly("control_period", &TeleopPipeline::control_period, "[s]");
}

}  // namespace psvf::bindings
