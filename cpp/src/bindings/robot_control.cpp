// Bindings of the per-tick robot classes: TwistSolver, JointPid, ArmSim, CartesianVelocityController,
// TargetPositioner. Inputs are validated here (ValueError naming the argument); the C++ calls themselves
// never throw.
#include <optional>
#include <stdexcept>
#include <string>

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "psvf/robot/arm_sim.hpp"
#include "psvf/robot/cartesian_velocity_controller.hpp"
#include "psvf/robot/joint_pid.hpp"
#include "psvf/robot/target_positioner.hpp"
#include "psvf/robot/twist_solver.hpp"
#include "robot_bindings.hpp"

namespace py = pybind11;

namespace psvf::bindings {
namespace {

// State properties (q, qd, setpoints, torques, ...) are returned as copies: a view of the object's
// buffer would change under the caller at the next step (``history.append(sim.q)`` would record the
// last state many times).
using Vec = Eigen::VectorXd;
using OptVec = std::optional<Eigen::VectorXd>;

JointPidGains make_gains(const RobotModel& model, const OptVec& kp, const OptVec& ki, const OptVec& kd,
                         const OptVec& i_limit, double bandwidth_hz, double damping_ratio) {
  JointPidGains g = JointPidGains::from_model(model, bandwidth_hz, damping_ratio);
  if (kp) g.kp = *kp;
  if (ki) g.ki = *ki;
  if (kd) g.kd = *kd;
  if (i_limit) g.i_limit = *i_limit;
  return g;
}

TwistSolverOptions make_solver_options(double sigma_threshold, double lambda_max, double limit_margin,
                                       double velocity_fraction) {
  TwistSolverOptions o;
  o.sigma_threshold = sigma_threshold;
  o.lambda_max = lambda_max;
  o.limit_margin = limit_margin;
  o.velocity_fraction = velocity_fraction;
  return o;
}

JointPidOptions make_pid_options(double dt, bool gravity_compensation, bool feedforward,
                                 double reference_time_constant, double max_tracking_error,
                                 bool friction_feedforward = true) {
  JointPidOptions o;
  o.friction_feedforward = friction_feedforward;
  o.dt = dt;
  o.gravity_compensation = gravity_compensation;
  o.feedforward = feedforward;
  o.reference_time_constant = reference_time_constant;
  o.max_tracking_error = max_tracking_error;
  return o;
}

Eigen::Isometry3d to_isometry(const Eigen::Matrix4d& T) {
  if (!T.allFinite()) throw std::invalid_argument("pose must be finite");
  if ((T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
    throw std::invalid_argument("pose must be a (4, 4) homogeneous transform with last row [0, 0, 0, 1]");
  }
  Eigen::Isometry3d iso;
  iso.matrix() = T;
  return iso;
}

py::dict gains_dict(const JointPidGains& g) {
  py::dict d;
  d["kp"] = g.kp;
  d["ki"] = g.ki;
  d["kd"] = g.kd;
  d["i_limit"] = g.i_limit;
  return d;
}

}  // namespace

void bind_robot_control(py::module_& m) {
  py::class_<TwistSolver>(m, "TwistSolver", R"doc(
Twist (6,) [v; w] (m/s, rad/s, base frame, at `frame`) -> joint velocities (n,) rad/s by damped least
squares: damping grows as the smallest singular value of the Jacobian falls below sigma_threshold,
joints near a limit and moving into it are weighted down, and the result is scaled (direction kept) to
stay within velocity_fraction * qd_max.)doc")
      .def(py::init([](const RobotModel& model, const std::optional<std::string>& frame, double sigma_threshold,
                       double lambda_max, double limit_margin, double velocity_fraction) {
             return new TwistSolver(model, frame_or_tip(model, frame),
                                    make_solver_options(sigma_threshold, lambda_max, limit_margin, velocity_fraction));
           }),
           py::arg("model"), py::arg("frame") = py::none(), py::arg("sigma_threshold") = TwistSolverOptions{}.sigma_threshold,
           py::arg("lambda_max") = TwistSolverOptions{}.lambda_max,
           py::arg("limit_margin") = TwistSolverOptions{}.limit_margin,
           py::arg("velocity_fraction") = TwistSolverOptions{}.velocity_fraction, py::keep_alive<1, 2>())
      .def(
          "solve",
          [](TwistSolver& self, const Vec& twist, const Vec& q) {
            check_vector(twist, 6, "twist");
            self.model().check_joint_vector(q, "q");
            Vec qd(self.model().n_joints());
            self.solve(twist, q, qd);
            return qd;
          },
          py::arg("twist"), py::arg("q"), "Joint velocities (n,) rad/s for twist (6,) at joints q (n,).")
      .def_property_readonly("last_sigma_min", &TwistSolver::last_sigma_min)
      .def_property_readonly("last_lambda", &TwistSolver::last_lambda)
      .def_property_readonly("last_scale", &TwistSolver::last_scale)
      .def_property_readonly("last_weights", [](const TwistSolver& self) { return Vec(self.last_weights()); })
      .def_property_readonly("last_jacobian", [](const TwistSolver& s) { return Eigen::MatrixXd(s.last_jacobian()); });

  py::class_<JointPid>(m, "JointPid", R"doc(
Joint PID with a setpoint integrated from the commanded joint velocity, anti-windup, torque limits and
gravity compensation. Gains default to JointPidGains.from_model(model, bandwidth_hz, damping_ratio).)doc")
      .def(py::init([](const RobotModel& model, const OptVec& kp, const OptVec& ki, const OptVec& kd,
                       const OptVec& i_limit, double dt, bool gravity_compensation, bool feedforward,
                       bool friction_feedforward, double reference_time_constant, double max_tracking_error,
                       double bandwidth_hz, double damping_ratio) {
             return new JointPid(model, make_gains(model, kp, ki, kd, i_limit, bandwidth_hz, damping_ratio),
                                 make_pid_options(dt, gravity_compensation, feedforward, reference_time_constant,
                                                  max_tracking_error, friction_feedforward));
           }),
           py::arg("model"), py::arg("kp") = py::none(), py::arg("ki") = py::none(), py::arg("kd") = py::none(),
           py::arg("i_limit") = py::none(), py::arg("dt") = 0.002, py::arg("gravity_compensation") = true,
           py::arg("feedforward") = true, py::arg("friction_feedforward") = true,
           py::arg("reference_time_constant") = JointPidOptions{}.reference_time_constant,
           py::arg("max_tracking_error") = JointPidOptions{}.max_tracking_error,
           py::arg("bandwidth_hz") = 5.0, py::arg("damping_ratio") = 1.0, py::keep_alive<1, 2>())
      .def(
          "update",
          [](JointPid& self, const Vec& qd_cmd, const Vec& q, const Vec& qd) {
            const int n = self.model().n_joints();
            check_vector(qd_cmd, n, "qd_cmd");
            check_vector(q, n, "q");
            check_vector(qd, n, "qd");
            Vec tau(n);
            self.update(qd_cmd, q, qd, tau);
            return tau;
          },
          py::arg("qd_cmd"), py::arg("q"), py::arg("qd"), "Torques (n,) N m for one control period.")
      .def("reset", [](JointPid& self, const Vec& q) { self.reset(q); }, py::arg("q"))
      .def(
          "gravity_torque",
          [](JointPid& self, const Vec& q) {
            self.model().check_joint_vector(q, "q");
            Vec g(self.model().n_joints());
            self.gravity_torque(q, g);
            return g;
          },
          py::arg("q"), "Gravity torques g(q) (n,) N m.")
      .def_property_readonly("setpoint", [](const JointPid& self) { return Vec(self.setpoint()); }, "Joint setpoint (n,) rad.")
      .def_property_readonly("velocity_setpoint", [](const JointPid& self) { return Vec(self.velocity_setpoint()); }, "Velocity reference (n,) rad/s.")
      .def_property_readonly("acceleration_setpoint", [](const JointPid& self) { return Vec(self.acceleration_setpoint()); },
                             "Acceleration reference (n,) rad/s^2.")
      .def_property_readonly("model_torque", [](const JointPid& self) { return Vec(self.last_model_torque()); },
                             "Gravity (+ feedforward) torque of the last update (n,) N m.")
      .def_property_readonly("integral", [](const JointPid& self) { return Vec(self.integral()); }, "Integral term (n,) N m.")
      .def_property_readonly("gains", [](const JointPid& p) { return gains_dict(p.gains()); })
      .def_property_readonly("dt", &JointPid::dt);

  m.def(
      "pid_gains_from_model",
      [](const RobotModel& model, double bandwidth_hz, double damping_ratio) {
        return gains_dict(JointPidGains::from_model(model, bandwidth_hz, damping_ratio));
      },
      py::arg("model"), py::arg("bandwidth_hz") = 5.0, py::arg("damping_ratio") = 1.0,
      "Default joint PID gains {kp, ki, kd, i_limit} (each (n,)) from the model's inertia.");

  py::class_<ArmSim>(m, "ArmSim", R"doc(
Rigid-body simulation of the arm from its URDF inertias (KDL RNE + joint-space inertia), viscous damping
and smoothed Coulomb friction, linearly implicit Euler at dt, joint limits as hard stops.)doc")
      .def(py::init([](const RobotModel& model, double dt, const OptVec& damping, const OptVec& friction,
                       const OptVec& armature, const Eigen::Vector3d& gravity, bool hard_stops, bool clip_torque,
                       double friction_velocity) {
             ArmSimOptions o;
             if (damping) o.damping = *damping;
             if (friction) o.friction = *friction;
             if (armature) o.armature = *armature;
             o.gravity = gravity;
             o.hard_stops = hard_stops;
             o.clip_torque = clip_torque;
             o.friction_velocity = friction_velocity;
             return new ArmSim(model, dt, o);
           }),
           py::arg("model"), py::arg("dt") = 0.001, py::arg("damping") = py::none(), py::arg("friction") = py::none(),
           py::arg("armature") = py::none(), py::arg("gravity") = Eigen::Vector3d(0, 0, -9.81), py::arg("hard_stops") = true,
           py::arg("clip_torque") = true, py::arg("friction_velocity") = 0.01, py::keep_alive<1, 2>())
      .def(
          "set_state",
          [](ArmSim& self, const Vec& q, const OptVec& qd) {
            self.set_state(q, qd ? *qd : Vec::Zero(self.model().n_joints()));
          },
          py::arg("q"), py::arg("qd") = py::none(), "Sets q (n,) rad and qd (n,) rad/s (default zero).")
      .def(
          "step",
          [](ArmSim& self, const Vec& tau, int n) {
            check_vector(tau, self.model().n_joints(), "tau");
            if (n < 1) throw std::invalid_argument("n must be >= 1, got " + std::to_string(n));
            for (int i = 0; i < n; ++i) {
              if (self.step(tau) != Status::kOk) {
                throw std::invalid_argument("ArmSim.step: the dynamics step at t = " + std::to_string(self.time()) +
                                            " s gives a non-finite state (singular joint-space inertia?); the "
                                            "state is unchanged");
              }
            }
          },
          py::arg("tau"), py::arg("n") = 1, "Advances n steps of dt with torques tau (n,) N m held.")
      .def_property_readonly("q", [](const ArmSim& self) { return Vec(self.q()); }, "Joint positions (n,) rad.")
      .def_property_readonly("qd", [](const ArmSim& self) { return Vec(self.qd()); }, "Joint velocities (n,) rad/s.")
      .def_property_readonly("qdd", [](const ArmSim& self) { return Vec(self.qdd()); }, "Joint accelerations of the last step (n,) rad/s^2.")
      .def_property_readonly("applied_torque", [](const ArmSim& self) { return Vec(self.applied_torque()); }, "Torques of the last step (n,) N m.")
      .def_property_readonly("time", &ArmSim::time, "Simulated time, s.")
      .def_property_readonly("dt", &ArmSim::dt)
      .def_property_readonly("stops_hit", &ArmSim::stops_hit, "Joints at a hard stop at the last step.")
      .def_property_readonly("model", &ArmSim::model, py::return_value_policy::reference_internal);

  py::class_<CartesianVelocityController>(m, "CartesianVelocityController", R"doc(
Twist in, torques out: TwistSolver + JointPid at dt (WAM: 0.002 s, 500 Hz).
update(twist (6,), q (n,), qd (n,)) -> tau (n,) N m. A non-finite twist commands zero velocity and holds
the pose; with strict=True (default) it then raises ValueError, with strict=False it returns the holding
torque.)doc")
      .def(py::init([](const RobotModel& model, const std::optional<std::string>& frame, double dt, const OptVec& kp,
                       const OptVec& ki, const OptVec& kd, const OptVec& i_limit, double bandwidth_hz,
                       double damping_ratio, bool gravity_compensation, bool feedforward, bool friction_feedforward,
                       double reference_time_constant, double max_tracking_error, double sigma_threshold,
                       double lambda_max, double limit_margin, double velocity_fraction) {
             return new CartesianVelocityController(
                 model, make_gains(model, kp, ki, kd, i_limit, bandwidth_hz, damping_ratio),
                 frame_or_tip(model, frame),
                 make_solver_options(sigma_threshold, lambda_max, limit_margin, velocity_fraction),
                 make_pid_options(dt, gravity_compensation, feedforward, reference_time_constant, max_tracking_error,
                                  friction_feedforward));
           }),
           py::arg("model"), py::arg("frame") = py::none(), py::arg("dt") = 0.002, py::arg("kp") = py::none(),
           py::arg("ki") = py::none(), py::arg("kd") = py::none(), py::arg("i_limit") = py::none(),
           py::arg("bandwidth_hz") = 5.0, py::arg("damping_ratio") = 1.0, py::arg("gravity_compensation") = true,
           py::arg("feedforward") = true, py::arg("friction_feedforward") = true,
           py::arg("reference_time_constant") = JointPidOptions{}.reference_time_constant,
           py::arg("max_tracking_error") = JointPidOptions{}.max_tracking_error,
           py::arg("sigma_threshold") = TwistSolverOptions{}.sigma_threshold,
           py::arg("lambda_max") = TwistSolverOptions{}.lambda_max,
           py::arg("limit_margin") = TwistSolverOptions{}.limit_margin,
           py::arg("velocity_fraction") = TwistSolverOptions{}.velocity_fraction, py::keep_alive<1, 2>())
      .def(
          "update",
          [](CartesianVelocityController& self, const Vec& twist, const Vec& q, const Vec& qd, bool strict) {
            const int n = self.model().n_joints();
            check_vector(twist, 6, "twist", false);
            check_vector(q, n, "q");
            check_vector(qd, n, "qd");
            Vec tau(n);
            const Status s = self.update(twist, q, qd, tau);
            if (s != Status::kOk && strict) {
              throw std::invalid_argument("twist must be finite (got NaN or infinity); the controller holds the pose");
            }
            return tau;
          },
          py::arg("twist"), py::arg("q"), py::arg("qd"), py::arg("strict") = true)
      .def("reset", [](CartesianVelocityController& self, const Vec& q) { self.reset(q); }, py::arg("q"),
           "Hold the pose q: setpoint = q, integral cleared.")
      .def_property_readonly("qd_command", [](const CartesianVelocityController& self) { return Vec(self.qd_command()); },
                             "Commanded joint velocity of the last update (n,) rad/s.")
      .def_property_readonly("setpoint", [](const CartesianVelocityController& self) { return Vec(self.setpoint()); }, "Joint setpoint (n,) rad.")
      .def_property_readonly("velocity_setpoint", [](const CartesianVelocityController& c) { return c.pid().velocity_setpoint(); },
                             "Filtered joint velocity reference (n,) rad/s tracked by the PID.")
      .def_property_readonly("twist_command", [](const CartesianVelocityController& c) { return Vec(c.twist_command()); },
                             "Twist of the last update (6,) (zero after a rejected one).")
      .def_property_readonly("torque", [](const CartesianVelocityController& self) { return Vec(self.torque()); }, "Torque of the last update (n,) N m.")
      .def_property_readonly("last_status", [](const CartesianVelocityController& c) { return psvf::to_string(c.last_status()); })
      .def_property_readonly("rejected_count", &CartesianVelocityController::rejected_count)
      .def_property_readonly("sigma_min", [](const CartesianVelocityController& c) { return c.solver().last_sigma_min(); },
                             "Smallest singular value of the Jacobian at the last update.")
      .def_property_readonly("damping", [](const CartesianVelocityController& c) { return c.solver().last_lambda(); },
                             "DLS damping lambda of the last update.")
      .def_property_readonly("velocity_scale", [](const CartesianVelocityController& c) { return c.solver().last_scale(); },
                             "Velocity-limit scale (0, 1] of the last update.")
      .def_property_readonly("gains", [](const CartesianVelocityController& c) { return gains_dict(c.pid().gains()); })
      .def_property_readonly("dt", &CartesianVelocityController::dt)
      .def_property_readonly("model", &CartesianVelocityController::model, py::return_value_policy::reference_internal);

  py::class_<TargetPositioner>(m, "TargetPositioner", R"doc(
Moves the model's tip (the DENSO's `target`) to commanded poses: KDL LMA inverse kinematics within the
joint limits, then a synchronised quintic joint trajectory stepped at dt. pose is (4, 4) in the base
frame.)doc")
      .def(py::init([](const RobotModel& model, const OptVec& q0, double dt, double velocity_fraction, double qdd_max,
                       int ik_restarts, unsigned seed) {
             TargetPositionerOptions o;
             o.velocity_fraction = velocity_fraction;
             o.qdd_max = qdd_max;
             o.ik_restarts = ik_restarts;
             o.seed = seed;
             Vec q = q0 ? *q0 : Vec::Zero(model.n_joints()).cwiseMax(model.q_min()).cwiseMin(model.q_max()).eval();
             return new TargetPositioner(model, q, dt, o);
           }),
           py::arg("model"), py::arg("q0") = py::none(), py::arg("dt") = 0.002, py::arg("velocity_fraction") = 0.5,
           py::arg("qdd_max") = 3.0, py::arg("ik_restarts") = 30, py::arg("seed") = 1u, py::keep_alive<1, 2>())
      .def("move_to", [](TargetPositioner& self, const Eigen::Matrix4d& pose) { return self.move_to(to_isometry(pose)); },
           py::arg("pose"), "Plan to pose (4, 4); returns the trajectory duration, s.")
      .def(
          "move_to_pq",
          [](TargetPositioner& self, const Eigen::Vector3d& position, const Eigen::Vector4d& quat_xyzw) {
            return self.move_to(position, Eigen::Quaterniond(quat_xyzw(3), quat_xyzw(0), quat_xyzw(1), quat_xyzw(2)));
          },
          py::arg("position"), py::arg("quat_xyzw"),
          "Plan to a position (3,) m and scalar-last quaternion (4,); returns the duration, s.")
      .def("move_to_joints", &TargetPositioner::move_to_joints, py::arg("q_goal"))
      .def(
          "solve_ik",
          [](TargetPositioner& self, const Eigen::Matrix4d& pose, const OptVec& q_seed) -> std::optional<Vec> {
            Vec seed = q_seed ? *q_seed : self.q();
            self.model().check_joint_vector(seed, "q_seed");
            Vec out;
            if (!self.solve_ik(to_isometry(pose), seed, out)) return std::nullopt;
            return out;
          },
          py::arg("pose"), py::arg("q_seed") = py::none(), "Joints (n,) reaching pose within limits, or None.")
      .def(
          "step",
          [](TargetPositioner& self, int n) {
            if (n < 1) throw std::invalid_argument("n must be >= 1, got " + std::to_string(n));
            for (int i = 0; i < n; ++i) self.step();
          },
          py::arg("n") = 1, "Advance n periods of dt.")
      .def("set_q", &TargetPositioner::set_q, py::arg("q"))
      .def_property_readonly("q", [](const TargetPositioner& self) { return Vec(self.q()); }, "Joints (n,) rad.")
      .def_property_readonly("qd", [](const TargetPositioner& self) { return Vec(self.qd()); }, "Joint velocities (n,) rad/s.")
      .def_property_readonly("pose", [](const TargetPositioner& p) { return Eigen::Matrix4d(p.pose().matrix()); },
                             "Current target pose (4, 4) in the base frame.")
      .def_property_readonly("position", [](const TargetPositioner& p) { return Eigen::Vector3d(p.pose().translation()); },
                             "Current target position (3,) m.")
      .def_property_readonly("quaternion", [](const TargetPositioner& p) { return Eigen::Vector4d(p.orientation().coeffs()); },
                             "Current target orientation as a scalar-last quaternion (4,) (x, y, z, w).")
      .def_property_readonly("goal_pose", [](const TargetPositioner& p) { return Eigen::Matrix4d(p.goal_pose().matrix()); })
      .def_property_readonly("goal_q", [](const TargetPositioner& self) { return Vec(self.goal_q()); })
      .def_property_readonly("done", &TargetPositioner::done)
      .def_property_readonly("time", &TargetPositioner::trajectory_time, "Time along the trajectory, s.")
      .def_property_readonly("duration", &TargetPositioner::duration, "Trajectory duration, s.")
      .def_property_readonly("dt", &TargetPositioner::dt)
      .def_property_readonly("model", &TargetPositioner::model, py::return_value_policy::reference_internal);
}

}  // namespace psvf::bindings
