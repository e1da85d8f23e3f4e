#pragma once
/// \file teleop_pipeline.hpp
/// The in-process shared-control pipeline of the grasping experiment (paper section III-A):
/// input u → φ = M u → PSVF with δ* = [δ*_t δ*_r] rebuilt from the palm pose → palm twist
/// → plant (controller + arm), on a simulated clock.
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <memory>

#include "psvf/assist/assist_law.hpp"
#include "psvf/intent/goal_posterior.hpp"
#include "psvf/sim/palm_plant.hpp"
#include "psvf/core/positive_span_fixture.hpp"
#include "psvf/core/status.hpp"

namespace psvf::sim {

/// Where a trial stands.
enum class TrialState : int {
  kRunning = 0,  ///< neither success nor timeout yet
  kSuccess = 1,  ///< the palm entered the target region
  kTimeout = 2,  ///< the timeout elapsed first
};

/// One trial's shared-control loop. Construct once; begin_trial() per trial; step() per input period.
class TeleopPipeline {
 public:
  /// \param[in] plant         the robot (owned)
  /// \param[in] input_map     M (6×6): input u (dim 6, in [−1, 1]) → twist command φ [m/s, rad/s]
  /// \param[in] input_period  input sampling period [s] (> 0)
  /// \param[in] control_rate  control ticks per second [Hz]; input_period·control_rate must be whole
  /// \param[in] method        PSVF projection (kGreedy, as in the paper, or kCone)
  /// \param[in] capacity      largest number of fixture columns m_t + m_r (≥ 1)
  /// Throws std::invalid_argument naming the bad argument.
  TeleopPipeline(std::unique_ptr<PalmPlant> plant, const Eigen::Matrix<double, 6, 6>& input_map,
                 double input_period, int control_rate, Method method = Method::kGreedy, int capacity = 64);

  /// Starts a trial: moves the plant to the start pose, stores the targets. Validates and may allocate.
  /// \param[in] start_p, start_q    palm start pose [m], unit quaternion
  /// \param[in] target_p, target_q  the target pose (centre of the region)
  /// \param[in] points              translational boundary points (3 × m_t) [m]
  /// \param[in] quats               rotational boundary orientations (4 × m_r), columns x,y,z,w
  /// \param[in] c_tau               residual attenuation (dim 6), each in [0, 1]
  /// \param[in] timeout             trial length limit [s] (> 0)
  /// \param[in] region_radius       success radius [m]; region_angle success angle [rad] (negative: no
  ///                                region, the trial runs to its timeout, as for a replay)
  /// \return false if the plant cannot reach the start pose
  bool begin_trial(const Eigen::Vector3d& start_p, const Eigen::Quaterniond& start_q,
                   const Eigen::Vector3d& target_p, const Eigen::Quaterniond& target_q,
                   const Eigen::Matrix3Xd& points, const Eigen::Matrix4Xd& quats,
                   const Eigen::Matrix<double, 6, 1>& c_tau, double timeout, double region_radius,
                   double region_angle);

  /// Starts a trial over a scene's goals with an assistance law (instead of begin_trial's PSVF):
  /// each input period updates the posterior at the palm pose and runs law.step(). Success when the
  /// palm is within success_radius[g] and success_angle[g] of one of goal g's success poses.
  /// Validates and may allocate. The law and the posterior are shared with the caller, who can
  /// read their state (posterior, α, c_τ) between steps.
  /// \param[in] start_p, start_q   palm start pose [m], unit quaternion (the posterior is reset here)
  /// \param[in] law                the law, made for the posterior's goals
  /// \param[in] posterior          the goal posterior the law reads
  /// \param[in] success            per goal, the poses success is tested against (same G)
  /// \param[in] success_radius     per goal [m] (dim G, ≥ 0); success_angle per goal [rad] (dim G, ≥ 0)
  /// \param[in] timeout            trial length limit [s] (> 0)
  /// \return false if the plant cannot reach the start pose
  bool begin_assisted_trial(const Eigen::Vector3d& start_p, const Eigen::Quaterniond& start_q,
                            std::shared_ptr<assist::AssistLaw> law, std::shared_ptr<intent::GoalPosterior> posterior,
                            const intent::GoalSet& success, const Eigen::VectorXd& success_radius,
                            const Eigen::VectorXd& success_angle, double timeout);

  /// The goal whose success region holds (p, q) in an assisted trial, else −1.
  int goal_reached(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) const noexcept;
  /// The goal reached at success in an assisted trial (−1 before success or in a begin_trial trial).
  int reached_goal() const noexcept { return reached_goal_; }
  /// The law of the current assisted trial (null in a begin_trial trial).
  const assist::AssistLaw* law() const noexcept { return law_.get(); }
  const intent::GoalPosterior* posterior() const noexcept { return posterior_.get(); }

  /// One input period: φ = M u, δ* from the current palm pose, v = PSVF(φ, δ*) (or, in an
  /// assisted trial, the posterior update and v = law(φ, pose, posterior)), then the
  /// control ticks of the period with v, testing the region after every tick; stops early on
  /// success or timeout. Never allocates, never throws. Returns the state after the period.
  TrialState step(const Eigen::Matrix<double, 6, 1>& u) noexcept;

  /// Whether the palm pose (p, q) is inside the target region of the current trial.
  bool inside(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) const noexcept;

  TrialState state() const noexcept { return state_; }
  /// Simulated time since the start of the trial [s] (whole control ticks).
  double time() const noexcept { return ticks_ * dt_; }
  /// Time of the success tick [s], NaN before/without success.
  double success_time() const noexcept { return success_time_; }
  /// φ of the last period (dim 6).
  const Eigen::Matrix<double, 6, 1>& phi() const noexcept { return phi_; }
  /// Filtered twist v of the last period (dim 6).
  const Eigen::Matrix<double, 6, 1>& v() const noexcept { return v_; }
  /// Status of the last PSVF filter call.
  Status last_status() const noexcept { return status_; }
  /// Fixture columns δ* used by the last period (6 × (m_t + m_r)).
  Eigen::Ref<const Eigen::MatrixXd> delta_star() const noexcept { return delta_star_.leftCols(m_); }
  PalmPlant& plant() noexcept { return *plant_; }
  const PalmPlant& plant() const noexcept { return *plant_; }
  int ticks_per_input() const noexcept { return ticks_per_input_; }
  double control_period() const noexcept { return dt_; }

 private:
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  TrialState assisted_step(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) noexcept;
  TrialState run_ticks() noexcept;
  bool start(const Eigen::Vector3d& start_p, const Eigen::Quaterniond& start_q, double timeout);  // clock, plant
  std::unique_ptr<PalmPlant> plant_;
  Eigen::Matrix<double, 6, 6> input_map_;
  double dt_;
  int ticks_per_input_;
  int capacity_;
  PositiveSpanFixture fixture_;
  Eigen::Matrix3Xd points_;
  Eigen::Matrix4Xd quats_;
  Eigen::MatrixXd delta_star_;   // 6 × capacity
  int m_ = 0;
  Eigen::Vector3d target_p_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond target_q_ = Eigen::Quaterniond::Identity();
  double radius_ = 0.0, angle_ = 0.0, timeout_ = 0.0;
  long ticks_ = 0;
  double success_time_;
  TrialState state_ = TrialState::kTimeout;
  Status status_ = Status::kOk;
  Eigen::Matrix<double, 6, 1> phi_ = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> v_ = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::VectorXd phi_dyn_ = Eigen::VectorXd::Zero(6);
  Eigen::VectorXd v_dyn_ = Eigen::VectorXd::Zero(6);
  std::shared_ptr<assist::AssistLaw> law_;
  std::shared_ptr<intent::GoalPosterior> posterior_;
  intent::GoalSet success_;
  Eigen::VectorXd success_radius_, success_angle_;
  int reached_goal_ = -1;
};

}  // namespace psvf::sim
