#include "psvf/intent/goal_set.hpp"

#include <algorithm>
#include <string>

#include "../core/check.hpp"

namespace psvf::intent {

GoalSet::GoalSet(const std::vector<Eigen::Matrix3Xd>& positions, const std::vector<Eigen::Matrix4Xd>& quats) {
  if (positions.size() != quats.size())
    detail::fail("goals: " + std::to_string(positions.size()) + " position sets but " +
                 std::to_string(quats.size()) + " orientation sets");
  long total = 0;
  for (size_t g = 0; g < positions.size(); ++g) {
    const std::string name = "goals[" + std::to_string(g) + "]";
    if (positions[g].cols() < 1) detail::fail(name + ": needs at least one grasp pose, got 0");
    if (positions[g].cols() != quats[g].cols())
      detail::fail(name + ": " + std::to_string(positions[g].cols()) + " positions but " +
                   std::to_string(quats[g].cols()) + " quaternions");
    detail::require_finite(positions[g], (name + " positions").c_str());
    detail::require_finite(quats[g], (name + " quats").c_str());
    for (Eigen::Index j = 0; j < quats[g].cols(); ++j)
      if (!(quats[g].col(j).norm() > 1e-12))
        detail::fail(name + " quats: quaternion " + std::to_string(j) + " is zero");
    begin_.push_back(static_cast<int>(total));
    count_.push_back(static_cast<int>(positions[g].cols()));
    total += positions[g].cols();
  }
  positions_.resize(3, total);
  quats_.resize(4, total);
  for (size_t g = 0; g < positions.size(); ++g) {
    positions_.middleCols(begin_[g], count_[g]) = positions[g];
    for (int j = 0; j < count_[g]; ++j) quats_.col(begin_[g] + j) = quats[g].col(j).normalized();
  }
}

int GoalSet::max_count() const noexcept {
  int m = 0;
  for (int c : count_) m = std::max(m, c);
  return m;
}

}  // namespace psvf::intent
