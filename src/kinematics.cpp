// Kinematics: world poses of every frame of a RobotModel (hdc/kinematics.h).
#include "hdc/kinematics.h"

#include <cassert>

namespace hdc {

Kinematics::Kinematics(std::shared_ptr<const RobotModel> model)
    : model_(std::move(model)),
      pos_(static_cast<std::size_t>(model_->num_frames()), Eigen::Vector3d::Zero()),
      rot_(static_cast<std::size_t>(model_->num_frames()), Eigen::Matrix3d::Identity()) {}

Kinematics::Kinematics(const RobotSpec& spec) : Kinematics(std::make_shared<const RobotModel>(spec)) {}

void Kinematics::forward(const Eigen::Vector3d& root_pos, const Eigen::Quaterniond& root_quat,
                         const Eigen::Ref<const Eigen::VectorXd>& q) noexcept {
  assert(q.size() == model_->num_joints());
  const int n = model_->num_frames();
  pos_[0] = root_pos;
  rot_[0] = root_quat.normalized().toRotationMatrix();
  for (int i = 1; i < n; ++i) {
    const RobotModel::Frame& f = model_->frame(i);
    const auto p = static_cast<std::size_t>(f.parent);
    const auto s = static_cast<std::size_t>(i);
    pos_[s].noalias() = rot_[p] * f.origin;
    pos_[s] += pos_[p];
    if (f.joint >= 0) {
      const Eigen::Matrix3d rj = f.rotation * Eigen::AngleAxisd(q[f.joint], f.axis).toRotationMatrix();
      rot_[s].noalias() = rot_[p] * rj;
    } else {
      rot_[s].noalias() = rot_[p] * f.rotation;
    }
  }
}

void Kinematics::body_positions(BodySet s, Eigen::Ref<Eigen::Matrix3Xd> out) const noexcept {
  const std::vector<int>& frames = model_->body_frames(s);
  assert(out.cols() == static_cast<Eigen::Index>(frames.size()));
  for (std::size_t k = 0; k < frames.size(); ++k) out.col(static_cast<Eigen::Index>(k)) = pos_[static_cast<std::size_t>(frames[k])];
}

void Kinematics::body_positions(BodySet s, double* out_xyz) const noexcept {
  const std::vector<int>& frames = model_->body_frames(s);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Eigen::Vector3d& p = pos_[static_cast<std::size_t>(frames[k])];
    out_xyz[3 * k + 0] = p.x();
    out_xyz[3 * k + 1] = p.y();
    out_xyz[3 * k + 2] = p.z();
  }
}

Eigen::Vector3d Kinematics::center_of_mass() const noexcept {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i = 0; i < model_->num_links(); ++i) {
    const RobotModel::Frame& f = model_->frame(i);
    const auto s = static_cast<std::size_t>(i);
    c += f.mass * (pos_[s] + rot_[s] * f.com);
  }
  return c / model_->total_mass();
}

void Kinematics::root_pose_from(int position_frame, const Eigen::Vector3d& position_world, int orientation_frame,
                                const Eigen::Quaterniond& orientation_world,
                                const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Vector3d& root_pos,
                                Eigen::Quaterniond& root_quat) noexcept {
  // With the root at the origin, FK gives each frame's pose in the root frame; then
  // R_root = R_o,world · R_o,rootᵀ and p_root = p_world − R_root · p_rel.
  forward(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), q);
  const Eigen::Matrix3d r_root =
      orientation_world.normalized().toRotationMatrix() * rot_[static_cast<std::size_t>(orientation_frame)].transpose();
  root_quat = Eigen::Quaterniond(r_root).normalized();
  root_pos = position_world - r_root * pos_[static_cast<std::size_t>(position_frame)];
}

}  // namespace hdc
