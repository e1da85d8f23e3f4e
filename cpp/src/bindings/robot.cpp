// Robot models (URDF -> KDL), twist solver, joint PID, arm simulation, Cartesian velocity controller and
// target positioner, bound for numpy. Per-tick C++ calls return a Status; here a non-ok status raises
// ValueError naming the argument.
#include <optional>
#include <stdexcept>
#include <string>

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "robot_bindings.hpp"
#include "psvf/robot/robot_model.hpp"

namespace py = pybind11;

namespace psvf::bindings {

std::string frame_or_tip(const RobotModel& m, const std::optional<std::string>& frame) {
  return frame ? *frame : m.tip_frame();
}

void check_vector(const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Index n, const char* what,
                  bool finite) {
  if (v.size() != n) {
    throw std::invalid_argument(std::string(what) + " must have shape (" + std::to_string(n) + ",), got (" +
                                std::to_string(v.size()) + ",)");
  }
  if (finite && !v.allFinite()) {
    throw std::invalid_argument(std::string(what) + " must be finite (got NaN or infinity)");
  }
}

static void bind_model(py::module_& m) {
  py::class_<RobotModel, std::shared_ptr<RobotModel>>(m, "RobotModel", R"doc(
A serial arm from a URDF (urdfdom -> kdl_parser -> KDL chain base -> tip).

RobotModel(urdf_path, tip="", base=""): tip/base are link names; empty tip = the leaf farthest from the
root, empty base = the URDF root. Raises ValueError naming the file and frame for a missing or malformed
URDF or an unknown frame.)doc")
      .def(py::init<const std::string&, const std::string&, const std::string&>(), py::arg("urdf_path"),
           py::arg("tip") = "", py::arg("base") = "")
      .def_static("from_string", &RobotModel::from_string, py::arg("urdf_xml"), py::arg("tip") = "",
                  py::arg("base") = "", py::arg("source_name") = "<string>",
                  "Model from URDF text; source_name names it in error messages.")
      .def_property_readonly("n_joints", &RobotModel::n_joints, "Number of moving joints n.")
      .def_property_readonly("joint_names", &RobotModel::joint_names, "Moving joints, base to tip (n).")
      .def_property_readonly("frame_names", &RobotModel::frame_names,
                             "Frames of the chain: the base link, then every link base to tip.")
      .def_property_readonly("base_frame", &RobotModel::base_frame)
      .def_property_readonly("tip_frame", &RobotModel::tip_frame, "Default frame of fk/jacobian.")
      .def_property_readonly("source", &RobotModel::source, "URDF path (or source name).")
      .def_property_readonly("name", &RobotModel::name, "Robot name in the URDF.")
      .def_property_readonly("q_min", &RobotModel::q_min, "Lower joint limits (n,), rad.")
      .def_property_readonly("q_max", &RobotModel::q_max, "Upper joint limits (n,), rad.")
      .def_property_readonly("qd_max", &RobotModel::qd_max, "Joint velocity limits (n,), rad/s.")
      .def_property_readonly("tau_max", &RobotModel::tau_max, "Joint torque limits (n,), N m.")
      .def_property_readonly("damping", &RobotModel::damping, "Viscous joint damping (n,), N m s/rad.")
      .def_property_readonly("friction", &RobotModel::friction, "Coulomb joint friction (n,), N m.")
      .def_property_readonly("armature", &RobotModel::armature, "Reflected rotor inertia (n,), kg m^2.")
      .def("frame_index", &RobotModel::frame_index, py::arg("frame"), "Index of a frame in frame_names.")
      .def(
          "fk",
          [](const RobotModel& self, const Eigen::VectorXd& q, const std::optional<std::string>& frame) {
            return Eigen::Matrix4d(self.fk(q, frame_or_tip(self, frame)).matrix());
          },
          py::arg("q"), py::arg("frame") = py::none(),
          "Pose of `frame` (default: tip) in the base frame as a (4, 4) homogeneous transform (m). q: (n,) rad.")
      .def(
          "jacobian",
          [](const RobotModel& self, const Eigen::VectorXd& q, const std::optional<std::string>& frame) {
            return Eigen::MatrixXd(self.jacobian(q, frame_or_tip(self, frame)));
          },
          py::arg("q"), py::arg("frame") = py::none(),
          "Geometric Jacobian (6, n) of `frame` (default: tip): rows [v; w] in the base frame, v at the "
          "frame's origin. q: (n,) rad.")
      .def("__repr__", [](const RobotModel& self) {
        return "<psvf RobotModel '" + self.name() + "' " + std::to_string(self.n_joints()) + " joints, " +
               self.base_frame() + " -> " + self.tip_frame() + ">";
      });
  m.def("robot_urdf_path", &robot_urdf_path, py::arg("name"),
        "Path of a shipped URDF ('wam', 'denso' or a file name) found by the C++ library.");
}

void bind_robot(py::module_& m) {
  bind_model(m);
  bind_robot_control(m);
}

}  // namespace psvf::bindings
