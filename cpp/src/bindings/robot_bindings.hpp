#pragma once
// Helpers shared by the robot binding sources (robot.cpp, robot_control.cpp).
#include <optional>
#include <string>

#include <Eigen/Core>
#include <pybind11/pybind11.h>

#include "psvf/robot/robot_model.hpp"

namespace psvf::bindings {
/// The frame name, or the model's tip when None.
std::string frame_or_tip(const RobotModel& m, const std::optional<std::string>& frame);
/// Throws std::invalid_argument (ValueError) unless v has n entries (and, if `finite`, no NaN/inf).
void check_vector(const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Index n, const char* what, bool finite = true);
/// ArmSim, TwistSolver, JointPid, CartesianVelocityController, TargetPositioner.
void bind_robot_control(pybind11::module_& m);
}  // namespace psvf::bindings
