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
//   The definition is the table kObservationTerms below (with the noise scales); these lines and
//   docs/design.md describe it, Python reads it as generated JSON.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <memory>
#include <string>

#include "hdc/error.h"
#include "hdc/kinematics.h"
#include "hdc/model_config.h"  // ObservationTerms
#include "hdc/motion.h"
#include "hdc/robot_state.h"

namespace hdc {

// ---- The observation layout table: the one definition of the terms, their order, their sizes
// and the scales of the paper's observation noise. ObservationLayout::make (offsets), the noise
// injector (sim/obs_noise.h) and observation_layout_json() read it; Python reads that JSON,
// committed as training/hdc_training/observation_layout.json, written from this table by
// hdc_observation_layout (`cmake --build B --target observation_layout_json`) and compared with
// it by the ctest "observation: layout JSON is the library's" — so the copies cannot drift.

// Noise groups of the paper's observation noise (OmniH2O, noise_teleop.yaml), in layout order:
// obs[i] += U(−1, 1) · scale · level. The names are those of hdc-eval --obs-noise-terms and of
// the recipe's obs_noise_terms; "goal" covers the whole g_t block.
struct ObservationNoiseGroup {
  const char* name;
  double scale;
};
inline constexpr std::array<ObservationNoiseGroup, 5> kObservationNoiseGroups{{
    {"dof_pos", 0.01}, {"dof_vel", 0.1}, {"ang_vel", 0.5}, {"gravity", 0.1}, {"goal", 0.05}}};

enum class ObservationBlock { State, Goal, Extra };  // s_t, g_t, the optional terms after g_t
inline constexpr const char* block_name(ObservationBlock b) noexcept {
  return b == ObservationBlock::State ? "state" : b == ObservationBlock::Goal ? "goal" : "extra";
}

// One term: per_joint·num_joints + per_body·num_bodies + fixed floats (num_bodies: the goal set's).
struct ObservationTermSpec {
  const char* name;
  ObservationBlock block;
  int per_joint, per_body, fixed;
  int noise;                      // index in kObservationNoiseGroups; −1: never noised (no sensor)
  bool ObservationTerms::*flag;   // optional term: the flag that turns it on; nullptr: always there
  constexpr int size(int num_joints, int num_bodies) const noexcept {
    return per_joint * num_joints + per_body * num_bodies + fixed;
  }
};

// The terms in order (index = ObservationTerm).
enum class ObservationTerm { DofPos, DofVel, AngVel, Gravity, GoalPosDiff, GoalRefPos, GoalRefVel, Latency, PrevAction };
inline constexpr std::array<ObservationTermSpec, 9> kObservationTerms{{
    {"dof_pos", ObservationBlock::State, 1, 0, 0, 0, nullptr},        // q
    {"dof_vel", ObservationBlock::State, 1, 0, 0, 1, nullptr},        // q̇
    {"ang_vel", ObservationBlock::State, 0, 0, 3, 2, nullptr},        // ω of the IMU body
    {"gravity", ObservationBlock::State, 0, 0, 3, 3, nullptr},        // gravity in the IMU frame
    {"goal_pos_diff", ObservationBlock::Goal, 0, 3, 0, 4, nullptr},   // [H⁻¹(p̂_j − p_j)]_j
    {"goal_ref_pos", ObservationBlock::Goal, 0, 3, 0, 4, nullptr},    // [H⁻¹(p̂_j − p_root)]_j
    {"goal_ref_vel", ObservationBlock::Goal, 0, 3, 0, 4, nullptr},    // [H⁻¹ v̂_j]_j
    {"latency", ObservationBlock::Extra, 0, 0, 1, -1, &ObservationTerms::latency},
    {"prev_action", ObservationBlock::Extra, 1, 0, 0, -1, &ObservationTerms::prev_action}}};
inline constexpr const ObservationTermSpec& term_spec(ObservationTerm t) noexcept {
  return kObservationTerms[static_cast<std::size_t>(t)];
}

namespace detail {
// Blocks in order, optional terms only after g_t, noise groups used in order (the injector draws
// its random numbers in layout order, group by group).
constexpr bool observation_table_is_ordered() noexcept {
  int noise = 0;
  for (std::size_t i = 0; i < kObservationTerms.size(); ++i) {
    const ObservationTermSpec& t = kObservationTerms[i];
    if (i > 0 && t.block < kObservationTerms[i - 1].block) return false;
    if ((t.flag != nullptr) != (t.block == ObservationBlock::Extra)) return false;
    if (t.noise >= 0 && t.noise != noise && t.noise != noise + 1) return false;
    if (t.noise >= 0) noise = t.noise;
  }
  return noise + 1 == static_cast<int>(kObservationNoiseGroups.size());
}
}  // namespace detail
static_assert(detail::observation_table_is_ordered(), "kObservationTerms: blocks, optional terms or noise groups out of order");

// The table (and the noise scales) as JSON, the text of training/hdc_training/observation_layout.json.
std::string observation_layout_json();

// Offsets of the terms inside one observation vector, from kObservationTerms.
struct ObservationLayout {
  int num_joints = 0, num_bodies = 0;
  int dof_pos = 0, dof_vel = 0, ang_vel = 0, gravity = 0;  // s_t terms
  int goal = 0;                                              // start of g_t
  int goal_pos_diff = 0, goal_ref_pos = 0, goal_ref_vel = 0;  // the three 3·J groups
  int latency = -1, prev_action = -1;                         // optional terms, -1 if absent
  int state_dim = 0, goal_dim = 0, dim = 0;
  std::array<int, kObservationTerms.size()> offset{};  // per term (ObservationTerm), -1 if absent
  std::array<int, kObservationTerms.size()> size{};    // per term, 0 if absent

  static ObservationLayout make(int num_joints, int num_bodies, ObservationTerms terms = {}) noexcept {
    ObservationLayout l;
    l.num_joints = num_joints;
    l.num_bodies = num_bodies;
    for (std::size_t i = 0; i < kObservationTerms.size(); ++i) {
      const ObservationTermSpec& t = kObservationTerms[i];
      if (t.flag && !(terms.*t.flag)) {
        l.offset[i] = -1;
        continue;
      }
      l.offset[i] = l.dim;
      l.size[i] = t.size(num_joints, num_bodies);
      l.dim += l.size[i];
      if (t.block == ObservationBlock::State) l.state_dim += l.size[i];
      if (t.block == ObservationBlock::Goal) l.goal_dim += l.size[i];
    }
    const auto at = [&l](ObservationTerm t) { return l.offset[static_cast<std::size_t>(t)]; };
    l.dof_pos = at(ObservationTerm::DofPos);
    l.dof_vel = at(ObservationTerm::DofVel);
    l.ang_vel = at(ObservationTerm::AngVel);
    l.gravity = at(ObservationTerm::Gravity);
    l.goal = l.goal_pos_diff = at(ObservationTerm::GoalPosDiff);
    l.goal_ref_pos = at(ObservationTerm::GoalRefPos);
    l.goal_ref_vel = at(ObservationTerm::GoalRefVel);
    l.latency = at(ObservationTerm::Latency);
    l.prev_action = at(ObservationTerm::PrevAction);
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
  // The value build() writes into the latency term: the control latency in seconds, in
  // [0, kMaxLatencySeconds] (a larger value is no control loop, and one beyond float range would
  // make every later build() fail). Status::InvalidArgument (nothing changed) outside that range
  // or for NaN, Status::State if the layout has no latency term.
  static constexpr double kMaxLatencySeconds = 1.0;
  Status set_latency(double seconds) noexcept {
    if (!has_latency_term()) return Status::State;
    if (!(seconds >= 0.0 && seconds <= kMaxLatencySeconds)) return Status::InvalidArgument;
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
