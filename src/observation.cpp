// The observation builder and the layout table as JSON (hdc/observation.h).
#include <cmath>

#include <nlohmann/json.hpp>

#include "hdc/observation.h"

namespace hdc {

Eigen::Matrix3d heading_inverse(const Eigen::Matrix3d& root) noexcept {
  const double yaw = std::atan2(root(1, 0), root(0, 0));  // heading of the root's x axis
  return Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

ObservationBuilder::ObservationBuilder(std::shared_ptr<const RobotModel> model, BodySet goal, ObservationTerms terms)
    : goal_(goal),
      layout_(ObservationLayout::make(model ? model->num_joints() : 0, model ? model->num_bodies(goal) : 0, terms)),
      kin_(model ? std::move(model) : throw Error(Status::InvalidArgument, "ObservationBuilder: no robot model")),
      body_pos_(3, layout_.num_bodies),
      ref_pos_(3, layout_.num_bodies),
      ref_vel_(3, layout_.num_bodies),
      prev_action_(Eigen::VectorXd::Zero(layout_.num_joints)) {
  // Positions of the goal bodies inside the full set, for build(state, MotionSample).
  const auto& full = kin_.model().body_frames(BodySet::Full);
  for (int f : kin_.model().body_frames(goal_)) {
    int col = -1;
    for (std::size_t k = 0; k < full.size(); ++k)
      if (full[k] == f) col = static_cast<int>(k);
    if (col < 0)
      throw Error(Status::Format, "ObservationBuilder: goal body '" + kin_.model().frame_name(f) +
                                      "' is not in the full body set (reference motions carry only that set)");
    pick_.push_back(col);
  }
}

Status ObservationBuilder::build(const RobotState& s, const Eigen::Ref<const Eigen::Matrix3Xd>& ref_pos,
                                 const Eigen::Ref<const Eigen::Matrix3Xd>& ref_vel, float* out) noexcept {
  const int nj = layout_.num_joints, nb = layout_.num_bodies;
  if (!out || s.q.size() != nj || s.qd.size() != nj || ref_pos.cols() != nb || ref_vel.cols() != nb)
    return Status::Shape;
  const ObservationLayout& l = layout_;
  for (int j = 0; j < nj; ++j) {
    out[l.dof_pos + j] = static_cast<float>(s.q[j]);
    out[l.dof_vel + j] = static_cast<float>(s.qd[j]);
  }
  const Eigen::Matrix3d r_imu = s.imu_quat.normalized().toRotationMatrix();
  const Eigen::Vector3d gravity = r_imu.transpose() * Eigen::Vector3d(0, 0, -1);
  for (int k = 0; k < 3; ++k) {
    out[l.ang_vel + k] = static_cast<float>(s.imu_gyro[k]);
    out[l.gravity + k] = static_cast<float>(gravity[k]);
  }

  kin_.forward(s.root_pos, s.root_quat, s.q);
  kin_.body_positions(goal_, body_pos_);
  const Eigen::Matrix3d h_inv = heading_inverse(kin_.rotation(kin_.model().root_frame()));
  const Eigen::Vector3d& p_root = kin_.position(kin_.model().root_frame());
  for (int b = 0; b < nb; ++b) {
    const Eigen::Vector3d d = h_inv * (ref_pos.col(b) - body_pos_.col(b));
    const Eigen::Vector3d r = h_inv * (ref_pos.col(b) - p_root);
    const Eigen::Vector3d u = h_inv * ref_vel.col(b);
    for (int k = 0; k < 3; ++k) {
      out[l.goal_pos_diff + 3 * b + k] = static_cast<float>(d[k]);
      out[l.goal_ref_pos + 3 * b + k] = static_cast<float>(r[k]);
      out[l.goal_ref_vel + 3 * b + k] = static_cast<float>(u[k]);
    }
  }
  if (l.latency >= 0) out[l.latency] = static_cast<float>(latency_s_);
  if (l.prev_action >= 0)
    for (int j = 0; j < nj; ++j) out[l.prev_action + j] = static_cast<float>(prev_action_[j]);
  for (int i = 0; i < l.dim; ++i)
    if (!std::isfinite(out[i])) return Status::NonFinite;
  return Status::Ok;
}

Status ObservationBuilder::set_prev_action(const Eigen::Ref<const Eigen::VectorXd>& targets) noexcept {
  if (!has_prev_action_term()) return Status::State;
  if (targets.size() != layout_.num_joints) return Status::Shape;
  if (!targets.allFinite()) return Status::NonFinite;
  prev_action_ = targets;
  return Status::Ok;
}

Status ObservationBuilder::set_prev_action(const float* targets) noexcept {
  if (!has_prev_action_term()) return Status::State;
  if (!targets) return Status::Shape;
  for (int j = 0; j < layout_.num_joints; ++j)
    if (!std::isfinite(targets[j])) return Status::NonFinite;
  for (int j = 0; j < layout_.num_joints; ++j) prev_action_[j] = targets[j];
  return Status::Ok;
}

Status ObservationBuilder::build(const RobotState& s, const MotionSample& ref, float* out) noexcept {
  const int nfull = kin_.model().num_bodies(BodySet::Full);
  if (ref.body_pos.cols() != nfull || ref.body_vel.cols() != nfull) return Status::Shape;
  for (std::size_t k = 0; k < pick_.size(); ++k) {
    ref_pos_.col(static_cast<Eigen::Index>(k)) = ref.body_pos.col(pick_[k]);
    ref_vel_.col(static_cast<Eigen::Index>(k)) = ref.body_vel.col(pick_[k]);
  }
  return build(s, ref_pos_, ref_vel_, out);
}

std::string observation_layout_json() {
  using json = nlohmann::ordered_json;
  json terms = json::array();
  for (const ObservationTermSpec& t : kObservationTerms)
    terms.push_back({{"name", t.name},
                     {"block", block_name(t.block)},
                     {"per_joint", t.per_joint},
                     {"per_body", t.per_body},
                     {"fixed", t.fixed},
                     {"noise", t.noise >= 0 ? json(kObservationNoiseGroups[static_cast<std::size_t>(t.noise)].name) : json()},
                     {"optional", t.flag != nullptr}});
  json scales = json::object();
  for (const ObservationNoiseGroup& g : kObservationNoiseGroups) scales[g.name] = g.scale;
  const json j = {
      {"about", "The observation layout of libhdc (docs/design.md, \"Observation\"), generated from the table "
                "kObservationTerms in include/hdc/observation.h; do not edit: cmake --build BUILD --target "
                "observation_layout_json rewrites it, the ctest \"observation: layout JSON is the library's\" checks it."},
      {"size", "per_joint * num_joints + per_body * num_goal_bodies + fixed"},
      {"terms", terms},
      {"noise_scales", scales}};
  return j.dump(2) + "\n";
}

}  // namespace hdc
