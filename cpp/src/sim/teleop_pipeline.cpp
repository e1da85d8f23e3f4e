#include "psvf/sim/teleop_pipeline.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "psvf/core/fixture_generators.hpp"
#include "psvf/core/rotations.hpp"

namespace psvf::sim {
namespace {
int ticks_of(double input_period, int control_rate) {
  if (!(input_period > 0.0) || !std::isfinite(input_period)) {
    throw std::invalid_argument("TeleopPipeline: input_period must be > 0, got " + std::to_string(input_period));
  }
  if (control_rate < 1) {
    throw std::invalid_argument("TeleopPipeline: control_rate must be >= 1, got " + std::to_string(control_rate));
  }
  const double t = input_period * control_rate;
  const long r = std::lround(t);
  if (r < 1 || std::abs(t - static_cast<double>(r)) > 1e-9) {
    throw std::invalid_argument("TeleopPipeline: input_period * control_rate must be a whole number of ticks, got " +
                                std::to_string(t));
  }
  return static_cast<int>(r);
}
}  // namespace

TeleopPipeline::TeleopPipeline(std::unique_ptr<PalmPlant> plant, const Eigen::Matrix<double, 6, 6>& input_map,
                               double input_period, int control_rate, Method method, int capacity)
    : plant_(std::move(plant)),
      input_map_(input_map),
      dt_(1.0 / control_rate),
      ticks_per_input_(ticks_of(input_period, control_rate)),
      capacity_(capacity),
      fixture_(6, 1.0, method, capacity),
      delta_star_(Eigen::MatrixXd::Zero(6, capacity > 0 ? capacity : 1)),
      success_time_(std::numeric_limits<double>::quiet_NaN()) {
  if (!plant_) throw std::invalid_argument("TeleopPipeline: plant must not be null");
  if (!input_map.allFinite()) throw std::invalid_argument("TeleopPipeline: input_map must be finite");
  if (capacity < 1) throw std::invalid_argument("TeleopPipeline: capacity must be >= 1, got " + std::to_string(capacity));
}

bool TeleopPipeline::begin_trial(const Eigen::Vector3d& start_p, const Eigen::Quaterniond& start_q,
                                 const Eigen::Vector3d& target_p, const Eigen::Quaterniond& target_q,
                                 const Eigen::Matrix3Xd& points, const Eigen::Matrix4Xd& quats,
                                 const Eigen::Matrix<double, 6, 1>& c_tau, double timeout, double region_radius,
                                 double region_angle) {
  const long m = points.cols() + quats.cols();
  if (m > capacity_) {
    throw std::invalid_argument("TeleopPipeline::begin_trial: points + quats columns (" + std::to_string(m) +
                                ") exceed the capacity " + std::to_string(capacity_));
  }
  if (!points.allFinite() || !quats.allFinite()) {
    throw std::invalid_argument("TeleopPipeline::begin_trial: points and quats must be finite");
  }
  if (!(timeout > 0.0)) {
    throw std::invalid_argument("TeleopPipeline::begin_trial: timeout must be > 0, got " + std::to_string(timeout));
  }
  if (!std::isfinite(region_radius) || !std::isfinite(region_angle)) {
    throw std::invalid_argument("TeleopPipeline::begin_trial: region_radius and region_angle must be finite");
  }
  fixture_.set_c_tau(Eigen::VectorXd(c_tau));  // validates [0, 1]
  law_.reset();
  posterior_.reset();
  reached_goal_ = -1;
  points_ = points;
  quats_ = quats;
  for (Eigen::Index j = 0; j < quats_.cols(); ++j) quats_.col(j).normalize();
  m_ = static_cast<int>(m);
  target_p_ = target_p;
  target_q_ = target_q.normalized();
  radius_ = region_radius;
  angle_ = region_angle;
  if (!start(start_p, start_q, timeout)) return false;
  state_ = inside(plant_->position(), plant_->orientation()) ? TrialState::kSuccess : TrialState::kRunning;
  if (state_ == TrialState::kSuccess) success_time_ = 0.0;
  return true;
}

bool TeleopPipeline::start(const Eigen::Vector3d& start_p, const Eigen::Quaterniond& start_q, double timeout) {
  timeout_ = timeout;
  ticks_ = 0;
  success_time_ = std::numeric_limits<double>::quiet_NaN();
  phi_.setZero();
  v_.setZero();
  status_ = Status::kOk;
  if (!plant_->move_to(start_p, start_q.normalized())) {
    state_ = TrialState::kTimeout;
    return false;
  }
  return true;
}

bool TeleopPipeline::begin_assisted_trial(const Eigen::Vector3d& start_p, const Eigen::Quaterniond& start_q,
                                          std::shared_ptr<assist::AssistLaw> law,
                                          std::shared_ptr<intent::GoalPosterior> posterior,
                                          const intent::GoalSet& success, const Eigen::VectorXd& success_radius,
                                          const Eigen::VectorXd& success_angle, double timeout) {
  const std::string where = "TeleopPipeline::begin_assisted_trial: ";
  if (!law) throw std::invalid_argument(where + "law must not be null");
  if (!posterior) throw std::invalid_argument(where + "posterior must not be null");
  const int G = posterior->size();
  if (success.size() != G)
    throw std::invalid_argument(where + "success: expected " + std::to_string(G) + " goals (as the posterior), got " +
                                std::to_string(success.size()));
  if (success_radius.size() != G || success_angle.size() != G)
    throw std::invalid_argument(where + "success_radius and success_angle: expected " + std::to_string(G) +
                                " entries each");
  if (!success_radius.allFinite() || !success_angle.allFinite() || (success_radius.array() < 0).any() ||
      (success_angle.array() < 0).any())
    throw std::invalid_argument(where + "success_radius and success_angle must be finite and >= 0");
  if (!(timeout > 0.0)) throw std::invalid_argument(where + "timeout must be > 0, got " + std::to_string(timeout));
  // a law made for other goals would refuse every step: catch it here
  Vec6 probe_v;
  if (law->step(Vec6::Zero(), start_p, start_q, *posterior, probe_v) == Status::kBadShape)
    throw std::invalid_argument(where + "law: made for other goals than the posterior's");
  law_ = std::move(law);
  posterior_ = std::move(posterior);
  success_ = success;
  success_radius_ = success_radius;
  success_angle_ = success_angle;
  points_.resize(3, 0);
  quats_.resize(4, 0);
  m_ = 0;
  radius_ = -1.0;  // no begin_trial region
  angle_ = -1.0;
  reached_goal_ = -1;
  if (!start(start_p, start_q, timeout)) return false;
  posterior_->reset(plant_->position(), plant_->orientation());
  reached_goal_ = goal_reached(plant_->position(), plant_->orientation());
  state_ = reached_goal_ >= 0 ? TrialState::kSuccess : TrialState::kRunning;
  if (state_ == TrialState::kSuccess) success_time_ = 0.0;
  return true;
}

int TeleopPipeline::goal_reached(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) const noexcept {
  if (!law_) return -1;
  for (int g = 0; g < success_.size(); ++g) {
    for (int i = success_.begin(g); i < success_.begin(g) + success_.count(g); ++i) {
      if ((success_.positions().col(i) - p).norm() > success_radius_[g]) continue;
      const Eigen::Map<const Eigen::Quaterniond> qi(success_.quats().col(i).data());
      if (rotation_angle(q, qi) <= success_angle_[g]) return g;
    }
  }
  return -1;
}

bool TeleopPipeline::inside(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) const noexcept {
  return (p - target_p_).norm() <= radius_ && rotation_angle(q, target_q_) <= angle_;
}

TrialState TeleopPipeline::step(const Eigen::Matrix<double, 6, 1>& u) noexcept {
  if (state_ != TrialState::kRunning) return state_;
  phi_ = input_map_ * u;
  const Eigen::Vector3d p = plant_->position();
  const Eigen::Quaterniond q = plant_->orientation();
  if (law_) return assisted_step(p, q);
  const int mt = static_cast<int>(points_.cols());
  const int mr = static_cast<int>(quats_.cols());
  if (mt > 0) fixtures::toward_points(points_, p, delta_star_.leftCols(mt));
  if (mr > 0) fixtures::toward_orientations(quats_, q, delta_star_.middleCols(mt, mr));
  phi_dyn_ = phi_;
  status_ = fixture_.filter(phi_dyn_, delta_star_.leftCols(m_), v_dyn_);
  v_ = v_dyn_;  // zero on an error status: the arm holds
  return run_ticks();
}

TrialState TeleopPipeline::assisted_step(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) noexcept {
  status_ = posterior_->update(p, q);
  if (status_ == Status::kOk) status_ = law_->step(phi_, p, q, *posterior_, v_);
  if (status_ != Status::kOk) v_.setZero();  // the arm holds
  return run_ticks();
}

TrialState TeleopPipeline::run_ticks() noexcept {
  for (int k = 0; k < ticks_per_input_; ++k) {
    plant_->step(v_, dt_);
    ++ticks_;
    const int g = goal_reached(plant_->position(), plant_->orientation());
    if (g >= 0 || (!law_ && inside(plant_->position(), plant_->orientation()))) {
      reached_goal_ = g;
      state_ = TrialState::kSuccess;
      success_time_ = time();
      break;
    }
    if (time() >= timeout_ - 1e-12) {
      state_ = TrialState::kTimeout;
      break;
    }
  }
  return state_;
}

}  // namespace psvf::sim
