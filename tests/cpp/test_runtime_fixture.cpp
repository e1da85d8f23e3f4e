// FixtureNode (psvf-fixture) over real LCM: φ from the gamepad through the corner mapping,
// δ* from the palm pose and the trial's target set ([δ_t* δ_r*] or coordinated 6-D), c_τ and
// method from the target set, stale input → zero command, no pose → no twist.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <random>
#include <vector>

#include "psvf/bus/nodes.hpp"
#include "runtime_test_util.hpp"

using namespace psvf;
using namespace psvf::bus;

namespace {

struct Rig : FixtureRig {
  std::vector<psvf_lcm::fixture_vectors_t> fixtures;

  explicit Rig(FixtureOptions o = {}) : FixtureRig(std::move(o)) {
    lc.subscribe(channels::kFixture, &Rig::on_fixture, this);
  }
  void on_fixture(const lcm::ReceiveBuffer*, const std::string&, const psvf_lcm::fixture_vectors_t* m) {
    fixtures.push_back(*m);
  }
  /// One tick; returns true if a twist (and its fixture vectors) came back.
  bool tick() {
    const std::size_t n = twists.size();
    const bool published = node.tick();
    receive_until([&] { return twists.size() != n; });
    receive_until([&] { return fixtures.size() >= twists.size(); });
    EXPECT_EQ(published, twists.size() > n);
    return twists.size() > n;
  }
  Eigen::Matrix<double, 6, 1> v() const { return Eigen::Map<const Eigen::Matrix<double, 6, 1>>(twists.back().v); }
  Eigen::Matrix<double, 6, 1> phi() const { return Eigen::Map<const Eigen::Matrix<double, 6, 1>>(twists.back().phi); }
  Eigen::MatrixXd delta_star() const {
    const auto& f = fixtures.back();
    Eigen::MatrixXd d(6, f.m);
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < f.m; ++j) d(i, j) = f.delta_star[i][j];
    return d;
  }
};

psvf_lcm::target_set_t target_set(const std::vector<Eigen::Vector3d>& pts, const std::vector<Eigen::Quaterniond>& qs,
                                  double c_tau, int8_t method) {
  psvf_lcm::target_set_t t{};
  t.utime = now_utime();
  t.trial_id = 5;
  t.num_points = int(pts.size());
  for (const auto& p : pts) t.points.push_back({p.x(), p.y(), p.z()});
  t.num_orientations = int(qs.size());
  for (const auto& q : qs) t.orientations.push_back({q.x(), q.y(), q.z(), q.w()});
  for (double& c : t.c_tau) c = c_tau;
  t.method = method;
  return t;
}

// Rotation vector of q_target ⊗ q⁻¹ (world frame), written out with Eigen's AngleAxis.
Eigen::Vector3d rotvec(const Eigen::Quaterniond& target, const Eigen::Quaterniond& q) {
  Eigen::AngleAxisd aa(target * q.inverse());
  double angle = aa.angle();
  Eigen::Vector3d axis = aa.axis();
  if (angle > M_PI) {
    angle = 2 * M_PI - angle;
    axis = -axis;
  }
  return axis * angle;
}

const Eigen::Vector3d kP(0.3, 0.0, 0.5);
const Eigen::Quaterniond kQ(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));

}  // namespace

TEST(RuntimeFixture, NoPoseNoTwistAndNoTargetsLeaveOnlyTheResidual) {
  Rig r;
  r.gamepad({1, 0, 0, 0, 0, 0});
  EXPECT_FALSE(r.tick());  // no palm pose yet: nothing is published, the controller holds
  r.pose(kP, kQ);
  r.gamepad({1, 0, 0, 0, 0, 0});
  ASSERT_TRUE(r.tick());
  const Eigen::Vector3d corner = Eigen::Vector3d::Ones() / std::sqrt(3.0);
  EXPECT_TRUE(r.phi().head<3>().isApprox(0.1 * corner, 1e-12));
  EXPECT_TRUE(r.v().isApprox(0.2 * r.phi(), 1e-12));  // m = 0: v = c_τ φ with the default c_τ 0.2
  EXPECT_EQ(r.fixtures.back().m, 0);
  EXPECT_EQ(r.twists.back().trial_id, -1);
}

TEST(RuntimeFixture, TargetSetGivesLinearAndRotationalColumnsAndTheTrialsSettings) {
  Rig r;
  const std::vector<Eigen::Vector3d> pts{{0.5, 0.1, 0.5}, {0.5, -0.1, 0.6}, {0.2, 0.2, 0.7}};
  const std::vector<Eigen::Quaterniond> qs{Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitX())),
                                           Eigen::Quaterniond(Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitY()))};
  r.send(channels::kTargetSet, target_set(pts, qs, 0.5, psvf_lcm::fixture_vectors_t::METHOD_CONE));
  r.pose(kP, kQ);
  r.gamepad({1, 0.5, 0, 0, 1, 0});  // linear corner 1 + half of corner 2, angular (1,1,1) corner
  ASSERT_TRUE(r.tick());
  const auto& f = r.fixtures.back();
  ASSERT_EQ(f.m, 5);
  EXPECT_EQ(int(f.method), int(psvf_lcm::fixture_vectors_t::METHOD_CONE));
  EXPECT_EQ(f.twist_seq, r.twists.back().seq);
  for (double c : f.c_tau) EXPECT_EQ(c, 0.5);
  EXPECT_EQ(r.twists.back().trial_id, 5);
  const Eigen::MatrixXd d = r.delta_star();
  for (int j = 0; j < 3; ++j) {
    EXPECT_TRUE(d.col(j).head<3>().isApprox(pts[j] - kP, 1e-12)) << j;
    EXPECT_TRUE(d.col(j).tail<3>().isZero()) << j;
  }
  for (int j = 0; j < 2; ++j) {
    EXPECT_TRUE(d.col(3 + j).head<3>().isZero()) << j;
    EXPECT_TRUE(d.col(3 + j).tail<3>().isApprox(rotvec(qs[j], kQ), 1e-9)) << j;
  }
  // v is the cone-projection fixture with c_τ 0.5 applied to the published φ and δ*.
  PositiveSpanFixture ref(6, 0.5, Method::kCone, 16);
  Eigen::VectorXd v(6);
  ASSERT_EQ(ref.filter(r.phi(), d, v), Status::kOk);
  EXPECT_TRUE(r.v().isApprox(v, 1e-12));
  EXPECT_FALSE(r.v().isApprox(r.phi(), 1e-3));  // the fixture changed the command
}

TEST(RuntimeFixture, StaleGamepadReadsAsZeroInput) {
  Rig r;
  r.pose(kP, kQ);
  r.gamepad({1, 0, 0, 0, 0, 0});
  ASSERT_TRUE(r.tick());
  EXPECT_GT(r.phi().norm(), 0.0);
  usleep(120'000);  // past the 100 ms input timeout
  r.pose(kP, kQ);   // the pose stays fresh
  ASSERT_TRUE(r.tick());
  EXPECT_TRUE(r.phi().isZero());
  EXPECT_TRUE(r.v().isZero());
  EXPECT_EQ(r.twists.back().input_utime, 0);
}

TEST(RuntimeFixture, CoordinatedPosesAndBadTargetSets) {
  FixtureOptions o;
  o.coordinated = true;
  o.rot_scale = 0.2;
  Rig r(o);
  const std::vector<Eigen::Vector3d> pts{{0.5, 0.1, 0.5}, {0.4, 0.0, 0.6}};
  const std::vector<Eigen::Quaterniond> qs{Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX())),
                                           Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()))};
  r.send(channels::kTargetSet, target_set(pts, qs, 0.3, psvf_lcm::fixture_vectors_t::METHOD_GREEDY));
  r.pose(kP, kQ);
  r.gamepad({1, 0, 0, 0, 0, 0});
  ASSERT_TRUE(r.tick());
  const Eigen::MatrixXd d = r.delta_star();
  ASSERT_EQ(d.cols(), 2);
  for (int j = 0; j < 2; ++j) {
    EXPECT_TRUE(d.col(j).head<3>().isApprox(pts[j] - kP, 1e-12));
    EXPECT_TRUE(d.col(j).tail<3>().isApprox(0.2 * rotvec(qs[j], kQ), 1e-9));
  }
  // Mismatched counts (coordinated needs pairs), c_τ out of range, non-unit quaternions: dropped.
  auto bad = target_set({pts[0]}, qs, 0.3, 0);
  r.send(channels::kTargetSet, bad);
  auto bad2 = target_set(pts, qs, 1.5, 0);
  r.send(channels::kTargetSet, bad2);
  auto bad3 = target_set(pts, qs, 0.3, 0);
  bad3.orientations[0][3] = 3.0;
  r.send(channels::kTargetSet, bad3);
  EXPECT_EQ(r.bus.counters().get("drop.PSVF_TARGET_SET.out_of_range"), 3);
  r.pose(kP, kQ);
  r.gamepad({1, 0, 0, 0, 0, 0});
  ASSERT_TRUE(r.tick());
  EXPECT_EQ(r.fixtures.back().m, 2);  // the good set is still in use
  for (double c : r.fixtures.back().c_tau) EXPECT_EQ(c, 0.3);
}
