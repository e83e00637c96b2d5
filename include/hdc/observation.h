// hdc/observation.h — the one definition of the policy observation o_t = [s_t, g_t] (docs/design.md),
// used by data collection, evaluation and deployment alike.
//
//   s_t (2·nj + 6):  q (nj) | q̇ (nj) | ω of the IMU body in its own frame (3) |
//                    gravity (0,0,−1) in the IMU body frame (3)             — 44 for the H1
//   g_t (9·J):       [H⁻¹(p̂_j − p_j)]_j | [H⁻¹(p̂_j − p_root)]_j | [H⁻¹ v̂_j]_j
//                    grouped by quantity, bodies in the set's order, H = yaw of the pelvis
//                    (heading of its x axis), p_j robot body positions by FK from the state,
//                    p̂_j, v̂_j the reference at the time the action will act (t + control_dt).
//   3-point (J = 3): 71 values; full (J = 23): 251.
//   Optional terms after g_t, in this order (docs/design.md, "Extensions to the contract"); a
//   model's hdc.config "observation" says which it was trained with ("latency": true, ...):
//     latency (1):      the control latency in seconds (observation to the target acting, a
//                       constant of the robot's pipeline): set_latency();
//     prev_action (nj): the joint targets commanded at the previous tick (the policy's own
//                       output; at reset the measured q): set_prev_action() after every step.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <memory>

#include "hdc/error.h"
#include "hdc/kinematics.h"
#include "hdc/model_config.h"  // ObservationTerms
#include "hdc/motion.h"
#include "hdc/robot_state.h"

namespace hdc {

// Offsets of the terms inside one observation vector.
struct ObservationLayout {
  int num_joints = 0, num_bodies = 0;
  int dof_pos = 0, dof_vel = 0, ang_vel = 0, gravity = 0;  // s_t terms
  int goal = 0;                                              // start of g_t
  int goal_pos_diff = 0, goal_ref_pos = 0, goal_ref_vel = 0;  // the three 3·J groups
  int latency = -1, prev_action = -1;                         // optional terms, -1 if absent
  int state_dim = 0, goal_dim = 0, dim = 0;

  static ObservationLayout make(int num_joints, int num_bodies, ObservationTerms terms = {}) noexcept {
    ObservationLayout l;
    l.num_joints = num_joints;
    l.num_bodies = num_bodies;
    l.dof_pos = 0;
    l.dof_vel = num_joints;
    l.ang_vel = 2 * num_joints;
    l.gravity = l.ang_vel + 3;
    l.state_dim = l.gravity + 3;
    l.goal = l.goal_pos_diff = l.state_dim;
    l.goal_ref_pos = l.goal + 3 * num_bodies;
    l.goal_ref_vel = l.goal_ref_pos + 3 * num_bodies;
    l.goal_dim = 9 * num_bodies;
    l.dim = l.state_dim + l.goal_dim;
    if (terms.latency) l.latency = l.dim++;
    if (terms.prev_action) {
      l.prev_action = l.dim;
      l.dim += num_joints;
    }
    return l;
  }
};

// Rotation about world z by −yaw of `root` (the heading frame's inverse, H⁻¹).
Eigen::Matrix3d heading_inverse(const Eigen::Matrix3d& root) noexcept;

// One builder per robot / thread (it owns an FK workspace); the model is shared.
class ObservationBuilder {
 public:
  // terms: the optional terms to append; the latency starts at 0 s, the previous action at 0.
  ObservationBuilder(std::shared_ptr<const RobotModel> model, BodySet goal, ObservationTerms terms = {});

  BodySet goal_set() const noexcept { return goal_; }
  bool has_latency_term() const noexcept { return layout_.latency >= 0; }
  // The value build() writes into the latency term: the control latency in seconds.
  // Status::InvalidArgument (nothing changed) if it is negative or not finite, Status::State if
  // the layout has no latency term.
  Status set_latency(double seconds) noexcept {
    if (!has_latency_term()) return Status::State;
    if (!(seconds >= 0.0) || !std::isfinite(seconds)) return Status::InvalidArgument;
    latency_s_ = seconds;
    return Status::Ok;
  }
  double latency() const noexcept { return latency_s_; }
  bool has_prev_action_term() const noexcept { return layout_.prev_action >= 0; }
  // The value build() writes into the previous-action term: num_joints targets (rad). Call it
  // with the measured q at reset and with the commanded targets after every control step.
  // Status::Shape (wrong size), NonFinite or State (no such term) leave the value unchanged.
  Status set_prev_action(const Eigen::Ref<const Eigen::VectorXd>& targets) noexcept;
  Status set_prev_action(const float* targets) noexcept;  // num_joints floats
  const Eigen::VectorXd& prev_action() const noexcept { return prev_action_; }
  const ObservationLayout& layout() const noexcept { return layout_; }
  int dim() const noexcept { return layout_.dim; }
  int num_bodies() const noexcept { return layout_.num_bodies; }
  const RobotModel& model() const noexcept { return kin_.model(); }

  // Writes dim() floats. ref_pos / ref_vel are 3 x num_bodies() in world frame, in the goal
  // set's order. Returns Status::Shape for mis-sized q/qd/refs and Status::NonFinite if the
  // result holds a NaN/Inf (out is written either way). No allocation, no throw.
  Status build(const RobotState& state, const Eigen::Ref<const Eigen::Matrix3Xd>& ref_pos,
               const Eigen::Ref<const Eigen::Matrix3Xd>& ref_vel, float* out) noexcept;
  // Same with the reference taken from a full-set MotionSample (e.g. ReferenceMotion::sample
  // at t + control_dt); the goal set's bodies are picked out of it.
  Status build(const RobotState& state, const MotionSample& ref, float* out) noexcept;

  // Robot body positions (3 x num_bodies(), world) of the last build — handy for metrics.
  const Eigen::Matrix3Xd& robot_body_positions() const noexcept { return body_pos_; }

 private:
  BodySet goal_;
  ObservationLayout layout_;
  Kinematics kin_;
  Eigen::Matrix3Xd body_pos_, ref_pos_, ref_vel_;  // workspaces
  std::vector<int> pick_;                          // goal-set columns in the full set
  double latency_s_ = 0.0;
  Eigen::VectorXd prev_action_;
};

}  // namespace hdc
