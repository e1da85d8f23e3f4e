#include "psvf/hal/sim_devices.hpp"

#include <cmath>
#include <map>
#include <stdexcept>

#include "psvf/hal/factory.hpp"

namespace psvf::hal {

// ---------------------------------------------------------------- WAM

Eigen::VectorXd SimWam::home() {
  Eigen::VectorXd q(7);
  q << 0.0, -0.5, 0.0, 2.0, 0.0, 0.9, 0.0;
  return q;
}

SimWam::SimWam(const std::string& robot, const Eigen::VectorXd& q0, double sim_rate_hz) {
  if (!(sim_rate_hz >= 500.0) || !std::isfinite(sim_rate_hz))
    throw std::invalid_argument("sim_rate_hz: must be >= 500, got " + std::to_string(sim_rate_hz));
  model_ = std::make_unique<RobotModel>(robot_urdf_path(robot), "palm");
  const int n = model_->n_joints();
  Eigen::VectorXd q = q0.size() == 0 ? home() : q0;
  if (q.size() != n)
    throw std::invalid_argument("q0: expected " + std::to_string(n) + " joint positions, got " +
                                std::to_string(q.size()));
  sim_ = std::make_unique<ArmSim>(*model_, 1.0 / sim_rate_hz);
  sim_->set_state(q, Eigen::VectorXd::Zero(n));
  JointPidOptions po;
  po.dt = 1.0 / sim_rate_hz;
  po.feedforward = false;  // holding: zero velocity reference
  hold_pid_ = std::make_unique<JointPid>(*model_, JointPidGains::from_model(*model_, 4.0), po);
  hold_pid_->reset(q);
  limits_ = {model_->q_min(), model_->q_max(), model_->qd_max(), model_->tau_max()};
  tau_.setZero(n);
  zero_.setZero(n);
  holding_ = true;
  braking_ = false;
}

Status SimWam::command_torque(const Eigen::Ref<const Eigen::VectorXd>& tau) noexcept {
  if (tau.size() != tau_.size()) {
    hold();
    return Status::kBadShape;
  }
  if (!tau.allFinite()) {
    hold();
    return Status::kNonFinite;
  }
  tau_ = tau.cwiseMax(-limits_.tau_max).cwiseMin(limits_.tau_max);
  holding_ = false;
  return Status::kOk;
}

void SimWam::hold() noexcept {
  if (!holding_) {
    braking_ = true;
    holding_ = true;
  }
}

void SimWam::advance(double dt) noexcept {
  const int steps = std::max(1, static_cast<int>(std::lround(dt / sim_->dt())));
  for (int i = 0; i < steps; ++i) {
    if (holding_) {
      // The device's own hold runs at the dynamics rate (the WAM's pucks servo faster than
      // the 500 Hz bus loop): brake, with the setpoint following the arm, until every joint is
      // below 0.01 rad/s, then hold there.
      if (braking_) {
        hold_pid_->reset(sim_->q());
        if (sim_->qd().cwiseAbs().maxCoeff() < 0.01) braking_ = false;
      }
      hold_pid_->update(zero_, sim_->q(), sim_->qd(), tau_);
    }
    sim_->step(tau_);
  }
}

void SimWam::read(JointState& out) noexcept {
  out.position = sim_->q();
  out.velocity = sim_->qd();
  out.effort = sim_->applied_torque();
}

// ---------------------------------------------------------------- DENSO

Eigen::VectorXd SimDenso::home() {
  Eigen::VectorXd q(6);
  q << 0.0, 0.3, 1.6, 0.0, -0.3, 0.0;
  return q;
}

Eigen::Isometry3d SimDenso::default_base() {
  Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
  b.translate(Eigen::Vector3d(1.2, 0.0, 0.0));
  b.rotate(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()));
  return b;
}

SimDenso::SimDenso(const std::string& robot, const Eigen::VectorXd& q0, double period, const Eigen::Isometry3d& base)
    : base_(base), period_(period) {
  model_ = std::make_unique<RobotModel>(robot_urdf_path(robot));
  Eigen::VectorXd q = q0.size() == 0 ? home() : q0;
  if (q.size() != model_->n_joints())
    throw std::invalid_argument("q0: expected " + std::to_string(model_->n_joints()) + " joint positions, got " +
                                std::to_string(q.size()));
  positioner_ = std::make_unique<psvf::TargetPositioner>(*model_, q, period);
}

Status SimDenso::command_pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) noexcept {
  if (!p.allFinite() || !q.coeffs().allFinite()) return Status::kNonFinite;
  Eigen::Isometry3d world = Eigen::Isometry3d::Identity();
  world.translate(p);
  world.rotate(q.normalized());
  try {
    positioner_->move_to(base_.inverse() * world);
  } catch (const std::exception&) {
    return Status::kBadShape;
  }
  return Status::kOk;
}

void SimDenso::stop() noexcept {
  try {
    positioner_->move_to_joints(positioner_->q());
  } catch (const std::exception&) {
  }
}

void SimDenso::advance(double dt) noexcept {
  carry_ += dt;
  while (carry_ >= period_ * (1.0 - 1e-9)) {
    positioner_->step();
    carry_ -= period_;
  }
}

void SimDenso::read(JointState& out) noexcept {
  out.position = positioner_->q();
  out.velocity = positioner_->qd();
  out.effort.setZero(positioner_->q().size());
}

void SimDenso::target_pose(Eigen::Vector3d& p, Eigen::Quaterniond& q) noexcept {
  const Eigen::Isometry3d w = base_ * positioner_->pose();
  p = w.translation();
  q = Eigen::Quaterniond(w.rotation()).normalized();
}

// ---------------------------------------------------------------- factories

namespace {
std::map<std::string, ArmFactory>& arm_registry() {
  static std::map<std::string, ArmFactory> registry;
  return registry;
}
}  // namespace

void register_arm_backend(const std::string& name, ArmFactory factory) {
  if (name.empty() || name == "sim")
    throw std::invalid_argument("register_arm_backend: name '" + name + "' is empty or built in");
  if (!factory) throw std::invalid_argument("register_arm_backend: factory for '" + name + "' is empty");
  arm_registry()[name] = std::move(factory);
}

std::vector<std::string> arm_backends() {
  std::vector<std::string> names{"sim"};
  for (const auto& [name, factory] : arm_registry()) names.push_back(name);
  return names;
}

std::unique_ptr<ArmDevice> make_arm(const ArmOptions& o) {
  if (o.backend == "sim") {
    Eigen::VectorXd q0 = Eigen::Map<const Eigen::VectorXd>(o.q0.data(), static_cast<Eigen::Index>(o.q0.size()));
    return std::make_unique<SimWam>(o.robot, q0, o.sim_rate_hz);
  }
  if (auto it = arm_registry().find(o.backend); it != arm_registry().end()) {
    auto arm = it->second(o);
    if (!arm) throw std::invalid_argument("arm backend '" + o.backend + "': its factory returned no arm");
    return arm;
  }
  std::string known;
  for (const auto& n : arm_backends()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("arm backend: unknown '" + o.backend + "' (expected one of: " + known + ")");
}

std::unique_ptr<TargetPositioner> make_target_positioner(const PositionerOptions& o) {
  if (o.backend == "sim") {
    Eigen::VectorXd q0 = Eigen::Map<const Eigen::VectorXd>(o.q0.data(), static_cast<Eigen::Index>(o.q0.size()));
    return std::make_unique<SimDenso>(o.robot, q0);
  }
  throw std::invalid_argument("positioner backend: unknown '" + o.backend + "' (expected sim)");
}

}  // namespace psvf::hal
