// Filters one command toward the vertices of a cube through the installed psvf::core and checks
// the closed-form result: with c_τ = 0 the part of φ pointing away from every vertex is removed.
#include <psvf/core/fixture_generators.hpp>
#include <psvf/core/positive_span_fixture.hpp>

#include <cmath>
#include <cstdio>

int main() {
  Eigen::Matrix3Xd cube(3, 8);
  int j = 0;
  for (int sx : {-1, 1})
    for (int sy : {-1, 1})
      for (int sz : {-1, 1}) cube.col(j++) = Eigen::Vector3d(0.5 + 0.1 * sx, 0.1 * sy, 0.1 * sz);
  Eigen::MatrixXd delta_star(6, 8);
  if (psvf::fixtures::toward_points(cube, Eigen::Vector3d::Zero(), delta_star) != psvf::Status::kOk)
    return 1;
  psvf::PositiveSpanFixture fixture(6, 0.0, psvf::Method::kCone, 8);
  Eigen::VectorXd phi(6), v(6);
  phi << -1.0, 0.0, 0.0, 0.0, 0.0, 0.3;  // away from the cube and a pure rotation
  if (fixture.filter(phi, delta_star, v) != psvf::Status::kOk) return 2;
  if (v.norm() > 1e-12) {
    std::printf("expected zero output, got norm %g\n", v.norm());
    return 3;
  }
  phi << 1.0, 0.0, 0.0, 0.0, 0.0, 0.3;  // toward the cube centre: the translation passes
  fixture.filter(phi, delta_star, v);
  if (std::abs(v[0] - 1.0) > 1e-12 || v.tail<5>().norm() > 1e-12) {
    std::printf("unexpected output %g %g\n", v[0], v.tail<5>().norm());
    return 4;
  }
  std::printf("psvf consumer ok\n");
  return 0;
}
