// reference_conditioner.h — makes a raw reference motion trackable before the oracle follows it.
//
// Users' motions are retargeting outputs: the root may stay frozen while the legs keep the
// human's leg motion (the reference feet slide and lift), joints overshoot their limits, the
// clip starts far from the robot's pose with no fade-in, and the frame rate is whatever the
// mocap had. The oracle follows its reference exactly, so on such a reference it falls. The
// conditioner is the oracle's privileged preprocessing (it sees the whole motion in advance):
//
//   1. stance: both feet planted in the home stance (flat, home height and width) under the
//      robot's feet at the start (their midpoint and heading); the raw reference's foot contacts are detected (height, speed) and reported;
//   2. upper body (every joint that is not between the pelvis and a foot): the raw joints
//      clamped inside the spec's limits, low-passed without phase lag (forward-backward) and
//      rate-limited to a fraction of the spec's joint speeds;
//   3. pelvis: the raw pelvis height, roll, pitch and yaw relative to the raw first frame,
//      clamped to a standing range; the raw pelvis travel kept only within a small box (a
//      reference that walks is stood through: stepping is not this conditioner's job);
//   4. legs: the stance solver's feet-planted IK (stance.h) for that pelvis target;
//   5. balance: the whole-body CoM kept `com_margin` inside the support polygon of the planted
//      soles and the cart-table ZMP inside it, by shifting the pelvis target (corrections
//      dilated and smoothed over time, as the motion generator does);
//   6. start: everything blended from the robot's actual start state into the conditioned
//      reference over `blend_seconds` (smootherstep: no jump in acceleration).
// A raw reference that is already standable (its feet stay where the robot's feet are, within
// `pass_through_tolerance`, and its joints within their limits) is passed through unchanged.
//
// The goal a network sees and the metrics stay those of the raw reference (design: the user's
// motion); only the oracle tracks the conditioned one. condition() allocates (it builds a new
// ReferenceMotion): call it at episode start, not in the control loop. One conditioner per
// thread (it owns MuJoCo data).
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <mujoco/mujoco.h>

#include "hdc/motion.h"
#include "stance.h"

namespace hdc::sim {

struct ConditionerOptions {
  double blend_seconds = 1.0;       // start state → conditioned reference
  double smooth_seconds = 0.03;     // time constant of the zero-phase low-pass (joints, pelvis tilt)
  // ... of the pelvis position: it carries the CoM, whose acceleration moves the ZMP.
  double pelvis_smooth_seconds = 0.25;
  double velocity_fraction = 0.8;   // upper-body |q̇| ≤ this × the spec's velocity limit
  double limit_margin = 0.02;       // joints kept this far inside their limits [rad]
  double max_shift_x = 0.06;        // raw pelvis travel kept within this box [m] (heading frame)
  double max_shift_y = 0.04;
  double max_drop = 0.25;           // pelvis at most this far below its home height [m]
  double max_rise = 0.0;            // ... and at most this far above
  double max_roll = 0.2, max_pitch = 0.35, max_yaw = 0.6;  // pelvis orientation range [rad]
  double com_margin = 0.03;         // CoM at least this far inside the support polygon [m]
  double zmp_margin = 0.01;         // cart-table ZMP at least this far inside [m]
  double max_balance_shift = 0.08;  // the balance correction of the pelvis is capped here [m]
  int balance_passes = 4;
  double pass_through_tolerance = 0.01;   // raw feet within this of the robot's feet [m] (0.05 rad)
  double contact_height = 0.03;     // a raw foot is in contact below its lowest height + this [m]
  double contact_speed = 0.3;       // ... and slower than this [m/s]
  void validate() const;            // throws hdc::Error(InvalidArgument) naming the field
};

// What the conditioner found in the raw reference and what it made.
struct ConditionerReport {
  bool pass_through = false;        // the raw reference was standable and is tracked unchanged
  double raw_foot_slide_m = 0;      // the most a raw foot moved horizontally from its start
  double raw_foot_lift_m = 0;       // the most a raw foot rose above its lowest height
  double raw_contact_fraction = 0;  // frames where both raw feet are in contact (height, speed)
  double raw_limit_overshoot_rad = 0;  // the most a raw joint is past its limit
  double max_foot_error_m = 0;      // IK residual of the planted feet in the result
  double min_com_margin_m = 0;      // of the result's CoM inside the polygon
  double min_zmp_margin_m = 0;
  double max_velocity_ratio = 0;    // of the result's joints: max |q̇| / limit
};

class ReferenceConditioner {
 public:
  // `model` is the simulator's nominal MuJoCo model (copied), `spec` the robot's (it has
  // "feet"); throws hdc::Error as StanceSolver does, or for bad options.
  ReferenceConditioner(const RobotSpec& spec, const mjModel* model, ConditionerOptions options = {});

  // The reference the oracle should track for `raw` when the robot starts at (root_pos,
  // root_quat, q): on raw's control grid, or `raw` itself when it passes through. The result
  // stays valid until the next call (or as long as `raw` for a pass-through).
  const ReferenceMotion& condition(const ReferenceMotion& raw, const Eigen::Vector3d& root_pos,
                                   const Eigen::Quaterniond& root_quat, const Eigen::VectorXd& q);
  // The same with the start state read from MuJoCo data of the robot (the sim's mjData).
  const ReferenceMotion& condition(const ReferenceMotion& raw, const mjData* d);

  const ConditionerReport& report() const noexcept { return report_; }
  const ConditionerOptions& options() const noexcept { return opt_; }

 private:
  void plant_feet(const Eigen::Vector3d& root_pos, const Eigen::Quaterniond& root_quat, const Eigen::VectorXd& q);
  bool measure_raw(const ReferenceMotion& raw);

  ConditionerOptions opt_;
  StanceSolver solver_;
  std::vector<Eigen::Vector3d> home_foot_pos_;
  std::vector<Eigen::Quaterniond> home_foot_quat_;
  std::unique_ptr<ReferenceMotion> result_;
  ConditionerReport report_;
};

}  // namespace hdc::sim
