// Bindings of the assistance laws (psvf_assist): psvf._core.make_law, AssistLaw. The Python layer
// (psvf.assist) checks types first; parameter names and values are checked here by AssistParams.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "bindings.hpp"
#include "psvf/assist/assist_law.hpp"

namespace py = pybind11;

namespace psvf::bindings {

Eigen::Quaterniond xyzw_to_quat(const Eigen::Vector4d& q, const char* name);  // intent.cpp

assist::AssistParams assist_params(const std::string& law, const py::dict& params) {
  assist::AssistParams p;
  for (auto item : params) {
    const std::string key = py::str(item.first);
    if (py::isinstance<py::str>(item.second)) {
      p.set(key, item.second.cast<std::string>(), law);
    } else {
      p.set(key, item.second.cast<double>(), law);
    }
  }
  p.validate();
  return p;
}

py::dict params_dict(const assist::AssistParams& p, const std::string& law) {
  py::dict d;
  for (const auto& k : assist::law_keys(law)) {
    if (k == "method") d[k.c_str()] = std::string(to_string(p.method));
    else d[k.c_str()] = p.get(k);
  }
  return d;
}

void bind_assist(py::module_& m) {
  using assist::AssistLaw;
  using assist::Vec6;
  py::class_<AssistLaw, std::shared_ptr<AssistLaw>>(m, "AssistLaw", "An assistance law (see psvf.assist)")
      .def("step",
           [](AssistLaw& law, const Vec6& phi, const Eigen::Vector3d& p, const Eigen::Vector4d& q,
              const intent::GoalPosterior& posterior) {
             Vec6 v;
             const Status st = law.step(phi, p, xyzw_to_quat(q, "q"), posterior, v);
             if (st == Status::kBadShape)
               throw std::invalid_argument("posterior: it is over other goals than the law's (" +
                                           std::to_string(posterior.size()) + " goals)");
             return v;
           },
           py::arg("phi"), py::arg("p"), py::arg("q"), py::arg("posterior"))
      .def_property_readonly("name", &AssistLaw::name)
      .def_property_readonly("alpha", [](const AssistLaw& l) { return l.diagnostics().alpha; })
      .def_property_readonly("c_tau", [](const AssistLaw& l) { return l.diagnostics().c_tau; })
      .def_property_readonly("goal", [](const AssistLaw& l) { return l.diagnostics().goal; })
      .def_property_readonly("columns", [](const AssistLaw& l) { return l.diagnostics().columns; })
      .def_property_readonly("fixture_matrix",
                             [](const AssistLaw& l) { return Eigen::MatrixXd(l.fixture_matrix()); })
      .def_property_readonly("params", [](const AssistLaw& l) { return params_dict(l.params(), l.name()); });

  m.def("make_law",
        [](const std::string& name, const py::dict& params, const intent::GoalPosterior& posterior) {
          assist::law_keys(name);
          return std::shared_ptr<AssistLaw>(assist::make_law(name, assist_params(name, params), posterior.goals()));
        },
        py::arg("name"), py::arg("params"), py::arg("posterior"));
  m.def("law_names", &assist::law_names);
  m.def("law_keys", &assist::law_keys, py::arg("law"));
  m.def("law_defaults", [](const std::string& law) { return params_dict(assist::AssistParams{}, law); },
        py::arg("law"), "the parameters `law` takes, with their defaults");
  m.def("confidence_c_tau",
        [](double conf, const py::dict& params) { return assist::confidence_c_tau(conf, assist_params("psvf_goal", params)); },
        py::arg("conf"), py::arg("params"));
  m.def("autonomous_twist",
        [](const Eigen::Vector3d& p, const Eigen::Vector4d& q, const Eigen::Vector3d& pg, const Eigen::Vector4d& qg,
           const py::dict& params) {
          return Vec6(assist::autonomous_twist(p, xyzw_to_quat(q, "q"), pg, xyzw_to_quat(qg, "q_goal"),
                                               assist_params("blend", params)));
        },
        py::arg("p"), py::arg("q"), py::arg("p_goal"), py::arg("q_goal"), py::arg("params"));
}

}  // namespace psvf::bindings
