#include "toolframe/control_kdl/kdl_arm.h"

#include <tinyxml2.h>

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <stdexcept>
#include <vector>

#include "toolframe/core/error.h"

namespace toolframe::control {

struct KdlArm::Impl {
  KDL::Chain chain;
  std::vector<int> joint_segment;  // the segment index moved by each joint
};

namespace {

Pose ToPose(const KDL::Frame& f) {
  Pose p;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) p.rotation(r, c) = f.M(r, c);
    p.translation[r] = f.p[r];
  }
  return p;
}

KDL::JntArray ToJnt(const Eigen::VectorXd& q, unsigned n) {
  if (q.size() != static_cast<Eigen::Index>(n))
    throw std::invalid_argument("KdlArm: q has the wrong size");
  KDL::JntArray a(n);
  for (unsigned i = 0; i < n; ++i) a(i) = q[static_cast<Eigen::Index>(i)];
  return a;
}

}  // namespace

KdlArm::KdlArm(const std::filesystem::path& urdf, const std::string& base_link,
               const std::string& palm_link)
    : impl_(std::make_unique<Impl>()) {
  const std::string file = urdf.string();
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(file.c_str()) != tinyxml2::XML_SUCCESS)
    throw InputError(file, "", std::string("not readable XML: ") + doc.ErrorStr());
  KDL::Tree tree;
  if (!kdl_parser::treeFromXml(&doc, tree)) throw InputError(file, "", "not a URDF KDL can parse");
  if (!tree.getChain(base_link, palm_link, impl_->chain))
    throw InputError(file, "", "no chain from link \"" + base_link + "\" to \"" + palm_link + "\"");
  const unsigned n = impl_->chain.getNrOfJoints();
  if (n == 0) throw InputError(file, "", "the chain has no moving joint");
  // Limits are not in KDL's chain: read them from the URDF's <joint><limit>.
  limits_.lower.resize(n);
  limits_.upper.resize(n);
  limits_.velocity.resize(n);
  unsigned j = 0;
  for (unsigned s = 0; s < impl_->chain.getNrOfSegments(); ++s) {
    const KDL::Joint& joint = impl_->chain.getSegment(s).getJoint();
    if (joint.getType() == KDL::Joint::None) continue;
    impl_->joint_segment.push_back(static_cast<int>(s));
    const std::string name = joint.getName();
    const tinyxml2::XMLElement* found = nullptr;
    for (const tinyxml2::XMLElement* e = doc.RootElement()->FirstChildElement("joint"); e;
         e = e->NextSiblingElement("joint")) {
      if (e->Attribute("name") && name == e->Attribute("name")) found = e;
    }
    const tinyxml2::XMLElement* limit = found ? found->FirstChildElement("limit") : nullptr;
    if (!limit || !limit->Attribute("lower") || !limit->Attribute("upper") ||
        !limit->Attribute("velocity"))
      throw InputError(file, "joint \"" + name + "\"",
                       "no <limit lower upper velocity>: the controller needs the joint's limits");
    limits_.lower[j] = limit->DoubleAttribute("lower");
    limits_.upper[j] = limit->DoubleAttribute("upper");
    limits_.velocity[j] = limit->DoubleAttribute("velocity");
    ++j;
  }
}

KdlArm::~KdlArm() = default;

int KdlArm::dof() const { return static_cast<int>(impl_->chain.getNrOfJoints()); }

Pose KdlArm::BaseFromPalm(const Eigen::VectorXd& q) const {
  KDL::ChainFkSolverPos_recursive fk(impl_->chain);
  KDL::Frame f;
  fk.JntToCart(ToJnt(q, impl_->chain.getNrOfJoints()), f);
  return ToPose(f);
}

std::vector<Pose> KdlArm::BaseFromLinks(const Eigen::VectorXd& q) const {
  KDL::ChainFkSolverPos_recursive fk(impl_->chain);
  const KDL::JntArray a = ToJnt(q, impl_->chain.getNrOfJoints());
  std::vector<Pose> out;
  for (const int s : impl_->joint_segment) {
    KDL::Frame f;
    fk.JntToCart(a, f, s + 1);  // the frame at the end of the joint's segment
    out.push_back(ToPose(f));
  }
  return out;
}

Jacobian KdlArm::PointJacobian(const Eigen::VectorXd& q, int link,
                               const Eigen::Vector3d& point_in_base) const {
  if (link < 0 || link >= dof()) throw std::invalid_argument("KdlArm: link out of range");
  KDL::ChainJntToJacSolver solver(impl_->chain);
  KDL::Jacobian jac(impl_->chain.getNrOfJoints());
  const KDL::JntArray a = ToJnt(q, impl_->chain.getNrOfJoints());
  // The Jacobian up to the link's segment, at its end frame's origin, in the base frame; then
  // moved to the point.
  solver.JntToJac(a, jac, impl_->joint_segment[static_cast<std::size_t>(link)] + 1);
  KDL::ChainFkSolverPos_recursive fk(impl_->chain);
  KDL::Frame f;
  fk.JntToCart(a, f, impl_->joint_segment[static_cast<std::size_t>(link)] + 1);
  jac.changeRefPoint(KDL::Vector(point_in_base.x() - f.p.x(), point_in_base.y() - f.p.y(),
                                 point_in_base.z() - f.p.z()));
  Jacobian out = Jacobian::Zero(6, dof());
  for (int c = 0; c <= link; ++c) {
    for (int r = 0; r < 6; ++r) out(r, c) = jac(static_cast<unsigned>(r), static_cast<unsigned>(c));
  }
  return out;
}

Jacobian KdlArm::PalmJacobian(const Eigen::VectorXd& q) const {
  return PointJacobian(q, dof() - 1, BaseFromPalm(q).translation);
}

}  // namespace toolframe::control
