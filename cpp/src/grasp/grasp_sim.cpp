#include "psvf/grasp/grasp_sim.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "psvf/core/rotations.hpp"

namespace psvf::grasp {
namespace {

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument(what); }

template <typename T>
std::string str(const T& v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void check_poses(const Eigen::Matrix3Xd& positions, const Eigen::Matrix4Xd& quats) {
  if (positions.cols() < 1) bad("positions: need at least one grasp pose, got 0 columns");
  if (quats.cols() != positions.cols())
    bad("quats_xyzw: expected 4 x " + str(positions.cols()) + ", got 4 x " + str(quats.cols()));
  if (!positions.allFinite()) bad("positions: non-finite value");
  if (!quats.allFinite()) bad("quats_xyzw: non-finite value");
  for (Eigen::Index i = 0; i < quats.cols(); ++i)
    if (quats.col(i).norm() < 1e-9) bad("quats_xyzw: column " + str(i) + " has zero length");
}

Eigen::Matrix4Xd normalised(const Eigen::Matrix4Xd& q) { return q.colwise().normalized(); }

}  // namespace

void GraspSimParams::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(std::isfinite(v) && v > 0.0)) bad(std::string(name) + ": must be finite and > 0, got " + str(v));
  };
  positive(step_size, "step_size");
  positive(rot_scale, "rot_scale");
  positive(position_tolerance, "position_tolerance");
  positive(orientation_tolerance, "orientation_tolerance");
  positive(cm_per_unit, "cm_per_unit");
  if (max_steps < 0) bad("max_steps: must be >= 0, got " + str(max_steps));
}

GraspSimulator::GraspSimulator(const Eigen::Matrix3Xd& positions, const Eigen::Matrix4Xd& quats_xyzw,
                               const GraspSimParams& params, Method method, double c_tau)
    : positions_(positions),
      quats_((check_poses(positions, quats_xyzw), normalised(quats_xyzw))),
      params_((params.validate(), params)),
      fixture_(6, c_tau, method, static_cast<int>(positions.cols())),
      selector_(static_cast<int>(positions.cols())),
      sel_positions_(3, positions.cols()),
      sel_quats_(4, positions.cols()),
      delta_star_(6, positions.cols()),
      v_(6) {}

void GraspSimulator::set_c_tau(double c_tau) { fixture_.set_c_tau(c_tau); }

const std::vector<int>& GraspSimulator::proximal(const Eigen::Vector3d& p) noexcept {
  selector_.select(positions_, p, params_.cm_per_unit);
  return selector_.indices();
}

int GraspSimulator::converged_to(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) const noexcept {
  const double tol2 = params_.position_tolerance * params_.position_tolerance;
  for (Eigen::Index i = 0; i < positions_.cols(); ++i) {
    if ((positions_.col(i) - p).squaredNorm() > tol2) continue;
    const Eigen::Quaterniond qi(quats_(3, i), quats_(0, i), quats_(1, i), quats_(2, i));
    if (rotation_angle(qi, q) <= params_.orientation_tolerance) return static_cast<int>(i);
  }
  return -1;
}

GraspRunResult GraspSimulator::run(const Eigen::Vector3d& p0, const Eigen::Quaterniond& q0,
                                   const Eigen::Ref<const Eigen::MatrixXd>& commands,
                                   Eigen::MatrixXd* trajectory) noexcept {
  GraspRunResult res;
  Eigen::Vector3d p = p0;
  Eigen::Quaterniond q = q0.normalized();
  const int n_cmd = commands.rows() == 6 ? static_cast<int>(std::min<Eigen::Index>(commands.cols(), params_.max_steps)) : 0;
  if (commands.rows() != 6 || !p.allFinite() || !q.coeffs().allFinite()) {
    res.status = commands.rows() != 6 ? Status::kBadShape : Status::kNonFinite;
    res.position = p;
    res.orientation = q;
    return res;
  }
  const bool record = trajectory != nullptr && trajectory->rows() >= 7 && trajectory->cols() >= n_cmd + 1;
  const double inv_rot = 1.0 / params_.rot_scale;
  auto store = [&](int k) {
    if (!record) return;
    trajectory->col(k).head<3>() = p;
    trajectory->col(k).segment<4>(3) = q.coeffs();
  };
  store(0);
  const double tol2 = params_.position_tolerance * params_.position_tolerance;
  for (int k = 0; k <= n_cmd; ++k) {
    const int m = selector_.select(positions_, p, params_.cm_per_unit);
    const std::vector<int>& idx = selector_.indices();
    if (m < 1) {
      res.status = Status::kNonFinite;
      break;
    }
    // converged before command k is applied: k commands were needed. Only when the nearest
    // grasp pose is within the position tolerance can any be, so the full scan runs only then.
    if ((positions_.col(idx[0]) - p).squaredNorm() <= tol2) {
      const int hit = converged_to(p, q);
      if (hit >= 0) {
        res.steps = k;
        res.target = hit;
        break;
      }
    }
    if (k == n_cmd) break;
    for (int j = 0; j < m; ++j) {
      sel_positions_.col(j) = positions_.col(idx[j]);
      sel_quats_.col(j) = quats_.col(idx[j]);
    }
    auto delta = delta_star_.leftCols(m);
    Status st = fixtures::toward_poses(sel_positions_.leftCols(m), sel_quats_.leftCols(m), p, q,
                                       params_.rot_scale, delta);
    if (st == Status::kOk) st = fixture_.filter(commands.col(k), delta, v_);
    if (st != Status::kOk) {
      res.status = st;
      break;
    }
    p += params_.step_size * v_.head<3>();
    q = integrate_world(q, v_.tail<3>() * inv_rot, params_.step_size);
    store(k + 1);
  }
  res.position = p;
  res.orientation = q;
  return res;
}

std::vector<GraspRunResult> run_sweep(const Eigen::Matrix3Xd& positions, const Eigen::Matrix4Xd& quats_xyzw,
                                      const GraspSimParams& params, const Eigen::Vector3d& p0,
                                      const Eigen::Quaterniond& q0, const double* commands, int num_seeds,
                                      int num_steps, const std::vector<double>& c_taus,
                                      const std::vector<Method>& methods, int threads) {
  check_poses(positions, quats_xyzw);
  params.validate();
  if (num_seeds < 0) bad("num_seeds: must be >= 0, got " + str(num_seeds));
  if (num_steps < 0) bad("num_steps: must be >= 0, got " + str(num_steps));
  if (commands == nullptr && num_seeds > 0 && num_steps > 0) bad("commands: null");
  // A non-finite command would stop its run with kNonFinite, which a sweep's table cannot tell
  // from "did not converge": refuse it here.
  if (commands != nullptr) {
    const std::size_t total = static_cast<std::size_t>(num_seeds) * static_cast<std::size_t>(num_steps) * 6;
    for (std::size_t i = 0; i < total; ++i)
      if (!std::isfinite(commands[i]))
        bad("commands: non-finite value at seed " + str(i / (6 * static_cast<std::size_t>(num_steps))) + ", step " +
            str((i / 6) % static_cast<std::size_t>(num_steps)) + ", entry " + str(i % 6));
  }
  for (double c : c_taus)
    if (!(c >= 0.0 && c <= 1.0)) bad("c_taus: each entry must be in [0, 1], got " + str(c));
  if (!p0.allFinite()) bad("p0: non-finite value");
  if (!q0.coeffs().allFinite() || q0.norm() < 1e-9) bad("q0: must be a finite non-zero quaternion");
  const std::size_t n_c = c_taus.size(), n_s = static_cast<std::size_t>(num_seeds);
  const std::size_t jobs = methods.size() * n_c * n_s;
  std::vector<GraspRunResult> out(jobs);
  if (jobs == 0) return out;
  // one simulator per (method, c_τ); built here so that construction errors throw on this thread
  std::vector<GraspSimulator> sims;
  sims.reserve(methods.size() * n_c);
  for (Method m : methods)
    for (double c : c_taus) sims.emplace_back(positions, quats_xyzw, params, m, c);
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(threads), jobs));
  std::atomic<std::size_t> next{0};
  auto worker = [&](int) {
    // each worker owns copies of the simulators it touches (run() mutates its workspace)
    std::vector<GraspSimulator> own;
    std::vector<int> own_of(sims.size(), -1);
    for (std::size_t j = next++; j < jobs; j = next++) {
      const std::size_t sim = j / n_s, seed = j % n_s;
      if (own_of[sim] < 0) {
        own_of[sim] = static_cast<int>(own.size());
        own.push_back(sims[sim]);
      }
      const Eigen::Map<const Eigen::MatrixXd> cmd(commands + seed * 6 * static_cast<std::size_t>(num_steps), 6,
                                                  num_steps);
      out[j] = own[static_cast<std::size_t>(own_of[sim])].run(p0, q0, cmd);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker, t);
  worker(0);
  for (auto& th : pool) th.join();
  return out;
}

}  // namespace psvf::grasp
