// RobotModel: the URDF (parsed by urdfdom) flattened into frames and checked against the spec.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <urdf_parser/urdf_parser.h>

#include "hdc/error.h"
#include "hdc/input_file.h"
#include "hdc/kinematics.h"

namespace hdc {
namespace {

Eigen::Vector3d to_eigen(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }

Eigen::Matrix3d to_eigen(const urdf::Rotation& r) {
  return Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

std::shared_ptr<const RobotModel> RobotModel::load(const std::string& spec_json_path) {
  return std::make_shared<const RobotModel>(RobotSpec::load(spec_json_path));
}

RobotModel::RobotModel(RobotSpec spec) : spec_(std::move(spec)) {
  const std::string& path = spec_.urdf_path;
  const std::string who = spec_.source.empty() ? std::string("robot spec") : spec_.source;
  const std::string xml = read_input_file(path, "URDF (named by " + who + ")", kMaxUrdfFileBytes);
  // urdfdom reports the reason of a parse failure on stderr (console_bridge) and returns null.
  const urdf::ModelInterfaceSharedPtr urdf_model = urdf::parseURDF(xml);
  if (!urdf_model) throw Error(Status::Format, path + ": not a valid URDF (urdfdom's reason is on stderr)");
  auto fail = [&](const std::string& msg) { throw Error(Status::Format, path + ": " + msg); };

  const urdf::LinkConstSharedPtr root = urdf_model->getRoot();
  if (!root) fail("no root link");
  if (root->name != spec_.root_body)
    fail("root link is '" + root->name + "' but " + who + " says root_body '" + spec_.root_body + "'");

  std::vector<int> joint_seen(spec_.joints.size(), 0);
  // Depth-first, so every parent precedes its children.
  std::function<void(const urdf::LinkConstSharedPtr&, int)> visit = [&](const urdf::LinkConstSharedPtr& link,
                                                                         int parent) {
    Frame f;
    f.name = link->name;
    f.parent = parent;
    if (link->inertial) {
      f.mass = link->inertial->mass;
      const urdf::Pose& o = link->inertial->origin;
      f.com = to_eigen(o.position);
    }
    if (parent >= 0) {
      const urdf::JointConstSharedPtr& j = link->parent_joint;
      f.origin = to_eigen(j->parent_to_joint_origin_transform.position);
      f.rotation = to_eigen(j->parent_to_joint_origin_transform.rotation);
      if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS) {
        const int idx = spec_.joint_index(j->name);
        if (idx < 0) fail("movable joint '" + j->name + "' is not in " + who);
        const JointSpec& js = spec_.joints[static_cast<std::size_t>(idx)];
        ++joint_seen[static_cast<std::size_t>(idx)];
        f.joint = idx;
        f.axis = to_eigen(j->axis);
        if (std::abs(f.axis.norm() - 1.0) > 1e-9) fail("joint '" + j->name + "': axis is not a unit vector");
        if (j->type == urdf::Joint::REVOLUTE) {
          if (!j->limits) fail("joint '" + j->name + "': revolute without <limit>");
          const auto& l = *j->limits;
          auto check = [&](const char* field, double urdf_v, double spec_v) {
            if (std::abs(urdf_v - spec_v) > 1e-9)
              fail("joint '" + j->name + "': " + field + " " + num(urdf_v) + " differs from " + who +
                   " (" + num(spec_v) + ")");
          };
          check("lower", l.lower, js.lower);
          check("upper", l.upper, js.upper);
          check("velocity", l.velocity, js.velocity);
          check("effort", l.effort, js.effort);
        }
      } else if (j->type != urdf::Joint::FIXED) {
        fail("joint '" + j->name + "': only revolute, continuous and fixed joints are supported");
      }
    }
    const int self = static_cast<int>(frames_.size());
    frames_.push_back(f);
    for (const auto& child : link->child_links) visit(child, self);
  };
  visit(root, -1);
  num_links_ = static_cast<int>(frames_.size());
  for (std::size_t i = 0; i < joint_seen.size(); ++i)
    if (joint_seen[i] != 1) fail("spec joint '" + spec_.joints[i].name + "' is not a movable joint of the URDF");

  for (const auto& e : spec_.extended_bodies) {
    if (frame_index(e.name) >= 0) throw Error(Status::Format, who + ": extended body '" + e.name + "' is also a URDF link");
    Frame f;
    f.name = e.name;
    f.parent = frame_index(e.parent);
    if (f.parent < 0 || f.parent >= num_links_)
      throw Error(Status::Format, who + ": extended body '" + e.name + "': parent '" + e.parent + "' is not a URDF link");
    f.origin = e.offset;
    frames_.push_back(f);
  }

  imu_frame_ = frame_index(spec_.imu_body);
  if (imu_frame_ < 0 || imu_frame_ >= num_links_)
    throw Error(Status::Format, who + ": imu_body '" + spec_.imu_body + "' is not a URDF link");
  auto need_link = [&](const char* field, const std::string& name) {
    const int idx = frame_index(name);
    if (idx < 0 || idx >= num_links_) throw Error(Status::Format, who + ": " + field + " '" + name + "' is not a URDF link");
  };
  if (spec_.has_feet) {
    need_link("feet.left", spec_.feet.left);
    need_link("feet.right", spec_.feet.right);
  }
  auto resolve = [&](BodySet s, std::vector<int>& out) {
    for (const auto& name : spec_.bodies(s)) {
      const int idx = frame_index(name);
      if (idx < 0)
        throw Error(Status::Format, who + ": body_sets." + body_set_name(s) + ": '" + name +
                                        "' is neither a URDF link nor an extended body");
      out.push_back(idx);
    }
  };
  resolve(BodySet::ThreePoint, three_point_);
  resolve(BodySet::Full, full_);
  for (int f : three_point_) {
    int pos = -1;
    for (std::size_t k = 0; k < full_.size(); ++k)
      if (full_[k] == f) pos = static_cast<int>(k);
    three_point_in_full_.push_back(pos);
  }
  for (int i = 0; i < num_links_; ++i) total_mass_ += frames_[static_cast<std::size_t>(i)].mass;
}

int RobotModel::frame_index(const std::string& name) const noexcept {
  for (std::size_t i = 0; i < frames_.size(); ++i)
    if (frames_[i].name == name) return static_cast<int>(i);
  return -1;
}

}  // namespace hdc
