// Bindings of the goal posterior (psvf_intent): psvf._core.GoalPosterior. The Python layer
// (psvf.intent) checks types and shapes first; these check what is left.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "psvf/intent/goal_posterior.hpp"

namespace py = pybind11;

namespace psvf::bindings {

Eigen::Quaterniond xyzw_to_quat(const Eigen::Vector4d& q, const char* name) {
  if (!q.allFinite() || !(q.norm() > 1e-12))
    throw std::invalid_argument(std::string(name) + ": expected a finite non-zero quaternion (x, y, z, w)");
  return Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized();
}

intent::GoalSet goal_set(const std::vector<Eigen::MatrixXd>& positions, const std::vector<Eigen::MatrixXd>& quats) {
  std::vector<Eigen::Matrix3Xd> p;
  std::vector<Eigen::Matrix4Xd> q;
  for (size_t g = 0; g < positions.size(); ++g) {
    if (positions[g].cols() != 3)
      throw std::invalid_argument("goals[" + std::to_string(g) + "] positions: expected shape (k, 3), got (" +
                                  std::to_string(positions[g].rows()) + ", " + std::to_string(positions[g].cols()) + ")");
    p.emplace_back(positions[g].transpose());
  }
  for (size_t g = 0; g < quats.size(); ++g) {
    if (quats[g].cols() != 4)
      throw std::invalid_argument("goals[" + std::to_string(g) + "] quats: expected shape (k, 4), got (" +
                                  std::to_string(quats[g].rows()) + ", " + std::to_string(quats[g].cols()) + ")");
    q.emplace_back(quats[g].transpose());
  }
  return intent::GoalSet(p, q);
}

void bind_intent(py::module_& m) {
  using intent::GoalPosterior;
  py::class_<GoalPosterior, std::shared_ptr<GoalPosterior>>(
      m, "GoalPosterior",
      "Recursive goal posterior L_t = gamma L_{t-1} - beta (d_g(x_t) - d_g(x_{t-1})), P = softmax(L) (see psvf.intent)")
      .def(py::init([](const std::vector<Eigen::MatrixXd>& positions, const std::vector<Eigen::MatrixXd>& quats,
                       double beta, double gamma, double rot_scale, const Eigen::VectorXd& prior) {
             intent::PosteriorParams p;
             p.beta = beta;
             p.gamma = gamma;
             p.rot_scale = rot_scale;
             return std::make_shared<GoalPosterior>(goal_set(positions, quats), p, prior);
           }),
           py::arg("positions"), py::arg("quats"), py::arg("beta"), py::arg("gamma"), py::arg("rot_scale"),
           py::arg("prior"))
      .def("reset",
           [](GoalPosterior& s, const Eigen::Vector3d& p, const Eigen::Vector4d& q) {
             s.reset(p, xyzw_to_quat(q, "q"));
           },
           py::arg("p"), py::arg("q"))
      .def("update",
           [](GoalPosterior& s, const Eigen::Vector3d& p, const Eigen::Vector4d& q) {
             s.update(p, xyzw_to_quat(q, "q"));
             return Eigen::VectorXd(s.probs());
           },
           py::arg("p"), py::arg("q"))
      .def("distances",
           [](const GoalPosterior& s, const Eigen::Vector3d& p, const Eigen::Vector4d& q) {
             Eigen::VectorXd d(s.size());
             s.distances(p, xyzw_to_quat(q, "q"), d.data());
             return d;
           },
           py::arg("p"), py::arg("q"))
      .def("nearest_pose", &GoalPosterior::nearest_pose, py::arg("g"))
      .def_property_readonly("probs", [](const GoalPosterior& s) { return Eigen::VectorXd(s.probs()); })
      .def_property_readonly("log_probs", [](const GoalPosterior& s) { return Eigen::VectorXd(s.log_probs()); })
      .def_property_readonly("log_odds", [](const GoalPosterior& s) { return Eigen::VectorXd(s.log_odds()); })
      .def_property_readonly("last_distances",
                             [](const GoalPosterior& s) { return Eigen::VectorXd(s.last_distances()); })
      .def_property_readonly("most_likely", &GoalPosterior::most_likely)
      .def_property_readonly("confidence", &GoalPosterior::confidence)
      .def_property_readonly("initialised", &GoalPosterior::initialised)
      .def_property_readonly("num_goals", &GoalPosterior::size)
      .def_property_readonly("beta", [](const GoalPosterior& s) { return s.params().beta; })
      .def_property_readonly("gamma", [](const GoalPosterior& s) { return s.params().gamma; })
      .def_property_readonly("rot_scale", [](const GoalPosterior& s) { return s.params().rot_scale; });
}

}  // namespace psvf::bindings
