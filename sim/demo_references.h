// demo_references.h — three short analytic reference motions for exercising the oracle before
// (and independently of) motion files: arm waves, knee bends with an arm overhead, and boxing
// with a torso twist. Each is the robot spec's home pose + smooth trajectories of the joints it
// names (humanoid joint names: torso, shoulder pitch/roll, elbow, hip pitch, knee, ankle); the
// pelvis pose keeps the soles where they are at home (knee bends lower the pelvis by the leg
// geometry: thigh and shin lengths from the spec's URDF).
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>

#include "hdc/motion.h"
#include "hdc/robot.h"

namespace hdc::sim {

enum class DemoMotion { ArmWaves, KneeBends, BoxingTwist };

const char* demo_motion_name(DemoMotion m) noexcept;

class DemoReferences {
 public:
  // Finds the joints the demos move in the spec (by name), takes its home pose and the leg
  // lengths of its URDF; throws hdc::Error(InvalidArgument) naming the spec and the first joint
  // it lacks, hdc::Error naming the URDF when it does not load.
  explicit DemoReferences(const RobotSpec& spec);

  int num_joints() const noexcept { return static_cast<int>(home_q_.size()); }
  // Thigh + shin [m] (URDF distances hip pitch → knee → ankle of the left leg).
  double leg_length() const noexcept { return leg_length_; }
  // Fills the pose, velocities and joint trajectory of `ref` (q, qd resized to num_joints;
  // body_pos and body_vel are left alone) with the reference at time t [s]. No allocation once
  // sized; not thread-safe (workspaces).
  void sample(DemoMotion m, double t, MotionSample& ref);
  // The same motion as a clip in the motion-file schema (for ReferenceMotion / track_motion).
  MotionClip clip(DemoMotion m, double seconds, double fps = 30.0);

 private:
  void pose(DemoMotion m, double t, double* q, double& z) const;

  // Joint indices in spec order: torso, left/right shoulder pitch, shoulder roll, elbow, and
  // per leg (left, right) hip pitch, knee, ankle.
  int torso_ = -1;
  std::array<int, 2> shoulder_pitch_{}, shoulder_roll_{}, elbow_{}, hip_pitch_{}, knee_{}, ankle_{};
  Eigen::VectorXd home_q_, qp_, qm_;
  double home_z_ = 0, home_bend_ = 0, leg_length_ = 0;
};

}  // namespace hdc::sim
