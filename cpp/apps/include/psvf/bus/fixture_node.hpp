#pragma once
/// \file fixture_node.hpp
/// FixtureNode — each input tick: gamepad → φ, palm pose + target set → δ*, v → bus.
#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

#include "psvf/bus/bus.hpp"
#include "psvf/bus/loop_stats.hpp"
#include "psvf/bus/validate.hpp"
#include "psvf/assist/assist_law.hpp"
#include "psvf/core/positive_span_fixture.hpp"
#include "psvf/intent/goal_posterior.hpp"
#include "psvf/hal/corner_mapping.hpp"

namespace psvf::bus {

struct FixtureOptions {
  double period = 0.03;                ///< input tick, s (paper: 30 ms)
  Eigen::VectorXd c_tau = Eigen::VectorXd::Constant(6, 0.2);  ///< default c_τ until a trial sets it
  Method method = Method::kGreedy;     ///< default method until a target set sets it
  int capacity = 128;                  ///< largest m (points + orientations)
  double input_timeout = 0.1;          ///< older gamepad samples read as zero input, s
  double pose_timeout = 0.1;           ///< older palm poses: no twist is published, s
  bool coordinated = false;            ///< δ* from 6-D poses (points[i], orientations[i]) instead of [δ_t* δ_r*]
  double rot_scale = 1.0;              ///< coordinated: weight of the rotational part
  std::string process = "psvf-fixture";
};

/// The Positive-Span Virtual Fixture as a process: every `period` it maps the latest gamepad
/// sample to φ (CornerMapping), builds δ* from the latest palm pose and the trial's target set
/// (toward_points / toward_orientations, or toward_poses), filters, and publishes the twist
/// and the fixture vectors used. A target set that names an assistance law (law, the scene's goals,
/// parameters) switches the trial to that law: each tick then updates the goal posterior at the
/// palm pose, runs the law and publishes intent_t (posterior, most likely goal, confidence, α or c_τ).
class FixtureNode {
 public:
  FixtureNode(Bus& bus, hal::CornerMapping mapping, FixtureOptions options);
  void run(double max_seconds = 0.0);
  /// Makes run() return (thread-safe).
  void request_stop() noexcept { stop_ = true; }
  /// One input tick (exposed for tests). Returns false when no twist was published.
  bool tick();
  /// The law of the current trial (null: the PSVF of the target set's points/orientations).
  const assist::AssistLaw* law() const noexcept { return law_.get(); }
  /// The goal posterior of the current trial (null without a law).
  const intent::GoalPosterior* posterior() const noexcept { return posterior_.get(); }

 private:
  Reject on_gamepad(const psvf_lcm::gamepad_t& m, int64_t recv_utime);
  Reject on_palm(const psvf_lcm::pose_t& m, int64_t recv_utime);
  Reject on_target_set(const psvf_lcm::target_set_t& m, int64_t recv_utime);
  Reject on_trial(const psvf_lcm::trial_event_t& m, int64_t recv_utime);
  /// Builds the law and posterior of a target set that names a law (kept when it is a repeat).
  Reject set_law(const psvf_lcm::target_set_t& m);
  void publish_intent(int64_t utime, int64_t twist_seq, Status st);
  Bus& bus_;
  hal::CornerMapping mapping_;
  FixtureOptions opt_;
  PositiveSpanFixture greedy_;
  PositiveSpanFixture cone_;
  PositiveSpanFixture* fixture_;  // the one of the trial's method
  StatusPublisher status_;
  RateMeter rate_;
  std::vector<double> axes_;
  int64_t axes_utime_ = 0, axes_recv_ns_ = -1;
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
  int64_t pose_utime_ = 0, pose_recv_ns_ = -1;
  Eigen::Matrix3Xd points_;
  Eigen::Matrix4Xd quats_;
  int32_t trial_id_ = -1;
  Eigen::MatrixXd delta_star_;
  Eigen::VectorXd phi_, v_;
  int64_t seq_ = 0;
  psvf_lcm::fixture_vectors_t fv_;
  std::vector<std::string> faults_;
  std::unique_ptr<assist::AssistLaw> law_;
  std::unique_ptr<intent::GoalPosterior> posterior_;
  psvf_lcm::target_set_t law_source_;  // the target set the law was built from (goals, law, params)
  psvf_lcm::intent_t intent_;
  std::atomic<bool> stop_{false};
};

}  // namespace psvf::bus
