// RobotModel: URDF (urdfdom) -> KDL tree (kdl_parser) -> chain base..tip, with joint limits.
#include "psvf/robot/robot_model.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <map>

#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <dlfcn.h>
#include <unistd.h>
#include <limits.h>
#include <stdlib.h>

// Where the shipped URDFs are relative to the file holding this code (set by cpp/robot.cmake):
// PSVF_ROBOTS_RELATIVE_DIRS, ';'-separated (e.g. "../share/psvf/robots;robots_data"), and the
// configured install prefix's copy PSVF_ROBOTS_INSTALL_DIR (for a static library, whose code ends
// up in an executable anywhere; empty in the Python wheel).
#ifndef PSVF_ROBOTS_RELATIVE_DIRS
#define PSVF_ROBOTS_RELATIVE_DIRS "../share/psvf/robots"
#endif
#ifndef PSVF_ROBOTS_INSTALL_DIR
#define PSVF_ROBOTS_INSTALL_DIR ""
#endif

namespace psvf {
namespace {

std::string known_links(const urdf::ModelInterface& m) {
  std::ostringstream s;
  bool first = true;
  for (const auto& kv : m.links_) {
    s << (first ? "" : ", ") << kv.first;
    first = false;
  }
  return s.str();
}

}  // namespace

RobotModel::RobotModel(const std::string& urdf_path, const std::string& tip, const std::string& base) {
  source_ = urdf_path;
  std::ifstream in(urdf_path);
  if (!in) {
    throw std::invalid_argument("RobotModel: URDF file '" + urdf_path + "' does not exist or cannot be read");
  }
  std::stringstream buf;
  buf << in.rdbuf();
  load(buf.str(), tip, base);
}

RobotModel RobotModel::from_string(const std::string& urdf_xml, const std::string& tip, const std::string& base,
                                   const std::string& source_name) {
  RobotModel m;
  m.source_ = source_name;
  m.load(urdf_xml, tip, base);
  return m;
}

void RobotModel::load(const std::string& xml, const std::string& tip_in, const std::string& base_in) {
  const std::string where = "URDF '" + source_ + "'";
  urdf::ModelInterfaceSharedPtr urdf_model = urdf::parseURDF(xml);
  if (!urdf_model) {
    throw std::invalid_argument("RobotModel: " + where + " is malformed (urdfdom could not parse it)");
  }
  name_ = urdf_model->getName();
  KDL::Tree tree;
  if (!kdl_parser::treeFromUrdfModel(*urdf_model, tree)) {
    throw std::invalid_argument("RobotModel: " + where + " could not be converted to a KDL tree");
  }
  const std::string base = base_in.empty() ? tree.getRootSegment()->first : base_in;
  if (!urdf_model->getLink(base)) {
    throw std::invalid_argument("RobotModel: base frame '" + base + "' is not a link of " + where +
                                " (links: " + known_links(*urdf_model) + ")");
  }
  std::string tip = tip_in;
  if (tip.empty()) {  // the leaf farthest from the root, counted in segments
    int best_depth = -1;
    std::function<void(const KDL::SegmentMap::const_iterator&, int)> walk =
        [&](const KDL::SegmentMap::const_iterator& it, int depth) {
          const auto& children = it->second.children;
          if (children.empty() && depth > best_depth) {
            best_depth = depth;
            tip = it->first;
          }
          for (const auto& c : children) walk(c, depth + 1);
        };
    walk(tree.getRootSegment(), 0);
  }
  if (!urdf_model->getLink(tip)) {
    throw std::invalid_argument("RobotModel: tip frame '" + tip + "' is not a link of " + where +
                                " (links: " + known_links(*urdf_model) + ")");
  }
  auto chain = std::make_shared<KDL::Chain>();
  if (!tree.getChain(base, tip, *chain) || (chain->getNrOfSegments() == 0 && base != tip)) {
    throw std::invalid_argument("RobotModel: no chain from base frame '" + base + "' to tip frame '" + tip +
                                "' in " + where);
  }
  chain_ = chain;
  n_ = static_cast<int>(chain_->getNrOfJoints());
  if (n_ == 0) {
    throw std::invalid_argument("RobotModel: chain '" + base + "' -> '" + tip + "' of " + where +
                                " has no moving joint");
  }
  q_min_.resize(n_);
  q_max_.resize(n_);
  qd_max_.resize(n_);
  tau_max_.resize(n_);
  damping_.setZero(n_);
  friction_.setZero(n_);
  armature_.setZero(n_);
  // psvf extension: <joint><dynamics armature="..."/></joint> (urdfdom ignores the attribute).
  std::map<std::string, double> armature_by_joint;
  {
    tinyxml2::XMLDocument doc;
    if (doc.Parse(xml.c_str()) == tinyxml2::XML_SUCCESS && doc.FirstChildElement("robot")) {
      for (auto* je = doc.FirstChildElement("robot")->FirstChildElement("joint"); je;
           je = je->NextSiblingElement("joint")) {
        const auto* dyn = je->FirstChildElement("dynamics");
        double a = 0.0;
        if (je->Attribute("name") && dyn && dyn->QueryDoubleAttribute("armature", &a) == tinyxml2::XML_SUCCESS) {
          if (!(std::isfinite(a) && a >= 0.0)) {
            throw std::invalid_argument("RobotModel: joint '" + std::string(je->Attribute("name")) + "' of " + where +
                                        " has a negative or non-finite armature");
          }
          armature_by_joint[je->Attribute("name")] = a;
        }
      }
    }
  }
  joint_names_.clear();
  frame_names_.assign(1, base);
  const double inf = std::numeric_limits<double>::infinity();
  int j = 0;
  for (unsigned s = 0; s < chain_->getNrOfSegments(); ++s) {
    const KDL::Segment& seg = chain_->getSegment(s);
    frame_names_.push_back(seg.getName());
    if (seg.getJoint().getType() == KDL::Joint::Fixed) continue;
    const std::string& jname = seg.getJoint().getName();
    urdf::JointConstSharedPtr uj = urdf_model->getJoint(jname);
    if (!uj) {
      throw std::invalid_argument("RobotModel: joint '" + jname + "' of " + where + " not found");
    }
    if (uj->type != urdf::Joint::REVOLUTE && uj->type != urdf::Joint::CONTINUOUS &&
        uj->type != urdf::Joint::PRISMATIC) {
      throw std::invalid_argument("RobotModel: joint '" + jname + "' of " + where +
                                  " must be revolute, continuous or prismatic");
    }
    if (!uj->limits || uj->limits->velocity <= 0.0 || uj->limits->effort <= 0.0) {
      throw std::invalid_argument("RobotModel: joint '" + jname + "' of " + where +
                                  " needs <limit> with positive velocity and effort");
    }
    joint_names_.push_back(jname);
    if (uj->type == urdf::Joint::CONTINUOUS) {
      q_min_[j] = -inf;
      q_max_[j] = inf;
    } else {
      if (!(uj->limits->lower < uj->limits->upper)) {
        throw std::invalid_argument("RobotModel: joint '" + jname + "' of " + where +
                                    " has lower limit >= upper limit");
      }
      q_min_[j] = uj->limits->lower;
      q_max_[j] = uj->limits->upper;
    }
    qd_max_[j] = uj->limits->velocity;
    tau_max_[j] = uj->limits->effort;
    if (uj->dynamics) {
      damping_[j] = uj->dynamics->damping;
      friction_[j] = uj->dynamics->friction;
    }
    if (auto it = armature_by_joint.find(jname); it != armature_by_joint.end()) armature_[j] = it->second;
    ++j;
  }
}

int RobotModel::frame_index(const std::string& frame) const {
  if (frame.empty()) return tip_index();
  for (std::size_t i = 0; i < frame_names_.size(); ++i) {
    if (frame_names_[i] == frame) return static_cast<int>(i);
  }
  std::ostringstream s;
  s << "RobotModel: unknown frame '" << frame << "' for the chain of URDF '" << source_ << "' (frames:";
  for (const auto& f : frame_names_) s << ' ' << f;
  s << ')';
  throw std::invalid_argument(s.str());
}

void RobotModel::check_joint_vector(const Eigen::Ref<const Eigen::VectorXd>& v, const char* what) const {
  if (v.size() != n_) {
    throw std::invalid_argument(std::string(what) + " must have " + std::to_string(n_) + " entries (joints of '" +
                                name_ + "'), got " + std::to_string(v.size()));
  }
  if (!v.allFinite()) {
    throw std::invalid_argument(std::string(what) + " must be finite (got NaN or infinity)");
  }
}

Eigen::Isometry3d RobotModel::fk(const Eigen::VectorXd& q, const std::string& frame) const {
  check_joint_vector(q, "q");
  const int idx = frame_index(frame);
  Kinematics kin(*this);
  Eigen::Isometry3d pose;
  kin.fk(q, idx, pose);
  return pose;
}

Jacobian6 RobotModel::jacobian(const Eigen::VectorXd& q, const std::string& frame) const {
  check_joint_vector(q, "q");
  const int idx = frame_index(frame);
  Kinematics kin(*this);
  Jacobian6 J(6, n_);
  kin.jacobian(q, idx, J);
  return J;
}

Kinematics::Kinematics(const RobotModel& model)
    : model_(model),
      fk_solver_(model.chain()),
      jac_solver_(model.chain()),
      q_(model.n_joints()),
      jac_(model.n_joints()) {
  joints_before_.assign(model.n_segments() + 1, 0);
  for (int s = 0; s < model.n_segments(); ++s) {
    const bool moving = model.chain().getSegment(s).getJoint().getType() != KDL::Joint::Fixed;
    joints_before_[s + 1] = joints_before_[s] + (moving ? 1 : 0);
  }
}

Status Kinematics::fk(const Eigen::Ref<const Eigen::VectorXd>& q, int frame_index, Eigen::Isometry3d& pose) noexcept {
  pose.setIdentity();
  if (q.size() != model_.n_joints() || frame_index < 0 || frame_index > model_.n_segments()) {
    return Status::kBadShape;
  }
  if (!q.allFinite()) return Status::kNonFinite;
  q_.data = q;
  KDL::Frame f;
  fk_solver_.JntToCart(q_, f, frame_index);
  Eigen::Matrix4d& m = pose.matrix();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = f.M(r, c);
    m(r, 3) = f.p(r);
  }
  return Status::kOk;
}

Status Kinematics::jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, int frame_index,
                            Eigen::Ref<Jacobian6> J) noexcept {
  if (J.cols() != model_.n_joints()) return Status::kBadShape;
  J.setZero();
  if (q.size() != model_.n_joints() || frame_index < 0 || frame_index > model_.n_segments()) {
    return Status::kBadShape;
  }
  if (!q.allFinite()) return Status::kNonFinite;
  q_.data = q;
  jac_solver_.JntToJac(q_, jac_, frame_index);
  J = jac_.data;
  const int nb = joints_before_[frame_index];
  if (nb < model_.n_joints()) J.rightCols(model_.n_joints() - nb).setZero();
  return Status::kOk;
}

std::string robot_data_object_dir() {
  Dl_info info{};
  std::string file;
  if (dladdr(reinterpret_cast<void*>(&robot_urdf_path), &info) != 0 && info.dli_fname != nullptr)
    file = info.dli_fname;
  char resolved[PATH_MAX];
  // The main program may be named as it was started (relative, or a bare name found on PATH).
  if (file.empty() || ::realpath(file.c_str(), resolved) == nullptr) {
    const ssize_t n = ::readlink("/proc/self/exe", resolved, sizeof(resolved) - 1);
    if (n <= 0) return "";
    resolved[n] = '\0';
  }
  std::string path(resolved);
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

std::vector<std::string> robot_data_dirs() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("PSVF_ROBOTS_DIR")) dirs.emplace_back(env);
  const std::string here = robot_data_object_dir();
  if (!here.empty()) {
    std::stringstream rel(PSVF_ROBOTS_RELATIVE_DIRS);
    std::string r;
    while (std::getline(rel, r, ';'))
      if (!r.empty()) dirs.push_back((std::filesystem::path(here) / r).lexically_normal().string());
  }
  if (std::string(PSVF_ROBOTS_INSTALL_DIR).size()) dirs.emplace_back(PSVF_ROBOTS_INSTALL_DIR);
  return dirs;
}

std::string robot_urdf_path(const std::string& name) {
  std::string file = name;
  if (name == "wam" || name == "wam7") file = "wam7.urdf";
  if (name == "denso" || name == "vs060") file = "vs060.urdf";
  std::string searched;
  for (const auto& d : robot_data_dirs()) {
    const std::string p = d + "/" + file;
    if (std::ifstream(p)) return p;
    searched += (searched.empty() ? "" : ", ") + d;
  }
  throw std::invalid_argument("robot_urdf_path: no URDF '" + file + "' for robot '" + name + "' in " +
                              (searched.empty() ? std::string("(no directory; set PSVF_ROBOTS_DIR)") : searched));
}

}  // namespace psvf
