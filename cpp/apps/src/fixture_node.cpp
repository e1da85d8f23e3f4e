#include "psvf/bus/fixture_node.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "psvf/core/fixture_generators.hpp"

#include "node_util.hpp"

namespace psvf::bus {

using detail::run_fixed_rate;

FixtureNode::FixtureNode(Bus& bus, hal::CornerMapping mapping, FixtureOptions options)
    : bus_(bus), mapping_(std::move(mapping)), opt_(std::move(options)),
      greedy_(6, opt_.c_tau, Method::kGreedy, opt_.capacity), cone_(6, opt_.c_tau, Method::kCone, opt_.capacity),
      fixture_(opt_.method == Method::kGreedy ? &greedy_ : &cone_), status_(bus, opt_.process, 0.2, {channels::kTwist}) {
  status_.claim();
  delta_star_.setZero(6, opt_.capacity);
  phi_.setZero(6);
  v_.setZero(6);
  axes_.reserve(16);
  points_.resize(3, 0);
  quats_.resize(4, 0);
  fv_.delta_star.resize(6);
  bus_.subscribe<psvf_lcm::gamepad_t>(channels::kGamepad, [this](const psvf_lcm::gamepad_t& m, int64_t t) {
    return on_gamepad(m, t);
  });
  bus_.subscribe<psvf_lcm::pose_t>(channels::kWamPalm, [this](const psvf_lcm::pose_t& m, int64_t t) {
    return on_palm(m, t);
  });
  bus_.subscribe<psvf_lcm::target_set_t>(channels::kTargetSet, [this](const psvf_lcm::target_set_t& m, int64_t t) {
    return on_target_set(m, t);
  });
  bus_.subscribe<psvf_lcm::trial_event_t>(channels::kTrial, [this](const psvf_lcm::trial_event_t& m, int64_t t) {
    return on_trial(m, t);
  });
}

Reject FixtureNode::on_gamepad(const psvf_lcm::gamepad_t& m, int64_t) {
  Reject r = validate(m);
  if (r != Reject::kNone) return r;
  axes_.assign(m.axes.begin(), m.axes.end());
  axes_utime_ = m.utime;
  axes_recv_ns_ = monotonic_ns();
  return Reject::kNone;
}

Reject FixtureNode::on_palm(const psvf_lcm::pose_t& m, int64_t) {
  Reject r = validate(m);
  if (r != Reject::kNone) return r;
  p_ = Eigen::Vector3d(m.position[0], m.position[1], m.position[2]);
  q_ = Eigen::Quaterniond(m.orientation[3], m.orientation[0], m.orientation[1], m.orientation[2]).normalized();
  pose_utime_ = m.utime;
  pose_recv_ns_ = monotonic_ns();
  return Reject::kNone;
}

Reject FixtureNode::on_target_set(const psvf_lcm::target_set_t& m, int64_t) {
  Reject r = validate(m, opt_.capacity, opt_.capacity);
  if (r != Reject::kNone) return r;
  if (!opt_.coordinated && m.num_points + m.num_orientations > opt_.capacity) return Reject::kOutOfRange;
  if (opt_.coordinated && m.num_points != m.num_orientations) return Reject::kOutOfRange;
  points_.resize(3, m.num_points);
  for (int j = 0; j < m.num_points; ++j)
    for (int i = 0; i < 3; ++i) points_(i, j) = m.points[j][i];
  quats_.resize(4, m.num_orientations);
  for (int j = 0; j < m.num_orientations; ++j) {
    for (int i = 0; i < 4; ++i) quats_(i, j) = m.orientations[j][i];
    quats_.col(j).normalize();
  }
  if (m.num_goal_poses > opt_.capacity) return Reject::kOutOfRange;
  if (!m.law.empty()) {
    r = set_law(m);
    if (r != Reject::kNone) return r;
  } else {
    law_.reset();
    posterior_.reset();
  }
  trial_id_ = m.trial_id;
  const Eigen::Map<const Eigen::VectorXd> c(m.c_tau, 6);
  greedy_.set_c_tau(c);
  cone_.set_c_tau(c);
  fixture_ = m.method == psvf_lcm::fixture_vectors_t::METHOD_CONE ? &cone_ : &greedy_;
  bus_.counters().add("target_sets");
  return Reject::kNone;
}

Reject FixtureNode::set_law(const psvf_lcm::target_set_t& m) {
  // The target set is republished while the trial runs: a repeat keeps the law and its posterior.
  const psvf_lcm::target_set_t& s = law_source_;
  if (law_ && m.trial_id == trial_id_ && m.law == s.law && m.goal_sizes == s.goal_sizes &&
      m.goal_positions == s.goal_positions && m.goal_orientations == s.goal_orientations &&
      m.param_names == s.param_names && m.param_values == s.param_values && m.method == s.method &&
      std::equal(m.c_tau, m.c_tau + 6, s.c_tau))
    return Reject::kNone;
  try {
    std::vector<Eigen::Matrix3Xd> pos;
    std::vector<Eigen::Matrix4Xd> quat;
    int k0 = 0;
    for (int32_t k : m.goal_sizes) {
      Eigen::Matrix3Xd p(3, k);
      Eigen::Matrix4Xd q(4, k);
      for (int j = 0; j < k; ++j) {
        for (int i = 0; i < 3; ++i) p(i, j) = m.goal_positions[static_cast<size_t>(k0 + j)][static_cast<size_t>(i)];
        for (int i = 0; i < 4; ++i) q(i, j) = m.goal_orientations[static_cast<size_t>(k0 + j)][static_cast<size_t>(i)];
      }
      pos.push_back(p);
      quat.push_back(q);
      k0 += k;
    }
    intent::GoalSet goals(pos, quat);
    assist::AssistParams params;
    params.c_tau = m.c_tau[0];
    params.method = m.method == psvf_lcm::fixture_vectors_t::METHOD_CONE ? Method::kCone : Method::kGreedy;
    for (size_t i = 0; i < m.param_names.size(); ++i) params.set(m.param_names[i], m.param_values[i], m.law);
    auto law = assist::make_law(m.law, params, goals);  // validates
    intent::PosteriorParams pp;
    pp.beta = params.beta;
    pp.gamma = params.gamma;
    pp.rot_scale = params.rot_scale;
    posterior_ = std::make_unique<intent::GoalPosterior>(std::move(goals), pp);
    law_ = std::move(law);
  } catch (const std::invalid_argument& e) {
    bus_.counters().add("fixture.bad_law");
    std::fprintf(stderr, "%s: target set %d: %s\n", opt_.process.c_str(), m.trial_id, e.what());
    return Reject::kOutOfRange;
  }
  law_source_ = m;
  intent_.posterior.assign(static_cast<size_t>(posterior_->size()), 0.0);
  intent_.law = m.law;
  bus_.counters().add("laws");
  return Reject::kNone;
}

void FixtureNode::publish_intent(int64_t utime, int64_t twist_seq, Status st) {
  const intent::GoalPosterior& post = *posterior_;
  intent_.utime = utime;
  intent_.twist_seq = twist_seq;
  intent_.trial_id = trial_id_;
  intent_.num_goals = post.size();
  for (int g = 0; g < post.size(); ++g) intent_.posterior[static_cast<size_t>(g)] = post.probs()[g];
  intent_.most_likely = post.most_likely();
  intent_.confidence = post.confidence();
  const assist::LawDiagnostics& d = law_->diagnostics();
  intent_.alpha = d.alpha;
  intent_.c_tau = d.c_tau;
  intent_.goal = d.goal;
  intent_.status = static_cast<int8_t>(st);
  bus_.publish(channels::kIntent, intent_);
}

Reject FixtureNode::on_trial(const psvf_lcm::trial_event_t& m, int64_t) {
  Reject r = validate(m);
  if (r != Reject::kNone) return r;
  if (m.event == psvf_lcm::trial_event_t::START) {
    const Eigen::Map<const Eigen::VectorXd> c(m.c_tau, 6);
    greedy_.set_c_tau(c);
    cone_.set_c_tau(c);
    fixture_ = m.method == psvf_lcm::fixture_vectors_t::METHOD_CONE ? &cone_ : &greedy_;
    trial_id_ = m.trial_id;
  }
  return Reject::kNone;
}

bool FixtureNode::tick() {
  const int64_t now = monotonic_ns();
  rate_.tick(now);
  faults_.clear();
  if (pose_recv_ns_ < 0 || double(now - pose_recv_ns_) * 1e-9 > opt_.pose_timeout) {
    faults_.push_back("no palm pose");
    return false;  // no twist: the controller's watchdog holds the arm
  }
  const bool input_fresh = axes_recv_ns_ >= 0 && double(now - axes_recv_ns_) * 1e-9 <= opt_.input_timeout;
  Eigen::Matrix<double, 6, 1> phi = Eigen::Matrix<double, 6, 1>::Zero();
  if (input_fresh) {
    mapping_.map(axes_.data(), static_cast<int>(axes_.size()), phi);
  } else {
    faults_.push_back("no gamepad input");
  }
  phi_ = phi;

  int m = 0;
  Status st = Status::kOk;
  if (law_) {
    st = posterior_->update(p_, q_);
    Eigen::Matrix<double, 6, 1> v;
    if (st == Status::kOk) st = law_->step(phi, p_, q_, *posterior_, v);
    v_ = v;
    if (st != Status::kOk) {
      bus_.counters().add(std::string("fixture.") + to_string(st));
      v_.setZero();
    }
  } else if (opt_.coordinated) {
    m = static_cast<int>(points_.cols());
    if (m > 0) st = fixtures::toward_poses(points_, quats_, p_, q_, opt_.rot_scale, delta_star_.leftCols(m));
  } else {
    const int mp = static_cast<int>(points_.cols());
    const int mq = static_cast<int>(quats_.cols());
    if (mp > 0) st = fixtures::toward_points(points_, p_, delta_star_.leftCols(mp));
    if (st == Status::kOk && mq > 0) st = fixtures::toward_orientations(quats_, q_, delta_star_.middleCols(mp, mq));
    m = mp + mq;
  }
  if (!law_ && st == Status::kOk) st = fixture_->filter(phi_, delta_star_.leftCols(m), v_);
  if (!law_ && st != Status::kOk) {
    bus_.counters().add(std::string("fixture.") + to_string(st));
    v_.setZero();
  }

  psvf_lcm::twist_cmd_t tw;
  tw.utime = now_utime();
  tw.seq = ++seq_;
  tw.input_utime = input_fresh ? axes_utime_ : 0;
  tw.pose_utime = pose_utime_;
  tw.trial_id = trial_id_;
  for (int i = 0; i < 6; ++i) {
    tw.phi[i] = phi_[i];
    tw.v[i] = v_[i];
  }
  tw.status = static_cast<int8_t>(st);
  bus_.publish(channels::kTwist, tw);
  if (law_) publish_intent(tw.utime, tw.seq, st);

  // A law's own fixture vectors (psvf, psvf_goal; none for the other laws), or the node's.
  const Eigen::Ref<const Eigen::MatrixXd> ds = law_ ? law_->fixture_matrix() : delta_star_.leftCols(m);
  m = static_cast<int>(ds.cols());
  fv_.utime = tw.utime;
  fv_.m = m;
  fv_.twist_seq = tw.seq;
  for (int i = 0; i < 6; ++i) {
    fv_.delta_star[i].resize(m);
    for (int j = 0; j < m; ++j) fv_.delta_star[i][j] = ds(i, j);
    fv_.c_tau[i] = law_ ? std::max(0.0, law_->diagnostics().c_tau) : fixture_->c_tau()[i];
  }
  fv_.picked.clear();
  const bool greedy = fixture_->method() == Method::kGreedy;
  if (law_) {
    // which of the law's vectors carry φ_Δ stays inside it; intent_t reports the law
  } else if (greedy) {
    for (int k = 0; k < fixture_->greedy().num_picked(); ++k) fv_.picked.push_back(fixture_->greedy().picked()[k]);
  } else {
    for (int k = 0; k < fixture_->cone().num_active(); ++k) fv_.picked.push_back(fixture_->cone().active()[k]);
  }
  fv_.num_picked = static_cast<int32_t>(fv_.picked.size());
  fv_.method = greedy ? psvf_lcm::fixture_vectors_t::METHOD_GREEDY
                                              : psvf_lcm::fixture_vectors_t::METHOD_CONE;
  bus_.publish(channels::kFixture, fv_);
  return true;
}

void FixtureNode::run(double max_seconds) {
  run_fixed_rate(
      status_, stop_, opt_.period, max_seconds,
      [this](int64_t next) {
        bus_.handle_until(next);
        tick();
        // Healthy once it is producing twists; waiting for a pose or input is reported as degraded.
        int8_t st = faults_.empty() ? psvf_lcm::status_t::HEALTHY : psvf_lcm::status_t::DEGRADED;
        status_.maybe_publish(st, rate_.rate(), faults_);
      },
      [] {});
  status_.maybe_publish(psvf_lcm::status_t::STOPPING, rate_.rate(), {}, true);
}

}  // namespace psvf::bus
