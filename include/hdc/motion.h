// hdc/motion.h — reference motions.
//
//   MotionClip       the raw frames of a motion file (LAFAN1 H1 CSV schema of docs/design.md:
//                    no header, 26 columns: pelvis x y z, quaternion x y z w, 19 joints in
//                    URDF order). Quaternions are stored w,x,y,z like every other API.
//   ReferenceMotion  a clip resampled to the control rate (linear for positions and joints,
//                    slerp for the root) with, per control frame, the full-set body positions
//                    by FK and their velocities by central differences; sample(t) interpolates.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <istream>
#include <memory>
#include <string>
#include <vector>

#include "hdc/kinematics.h"

namespace hdc {

// Value ranges of a motion (docs/reliability.md, "Value ranges"): a humanoid's root stays
// within a kilometre of the origin and no revolute joint turns more than one full turn either
// way (the H1's widest limit is ±4.45 rad). Within them every derived velocity stays finite.
constexpr double kMaxMotionPosition = 1e3;        // |root x, y, z| [m]
constexpr double kMaxMotionJoint = 2 * 3.14159265358979323846;  // |q| [rad]
constexpr double kMaxMotionSeconds = 86400;       // a clip's duration: one day [s]

struct MotionClip {
  double fps = 30.0;
  std::vector<Eigen::Vector3d> root_pos;
  std::vector<Eigen::Quaterniond> root_quat;  // w,x,y,z; unit
  Eigen::MatrixXd q;                           // num_joints x num_frames
  int num_frames() const noexcept { return static_cast<int>(root_pos.size()); }
  double duration() const noexcept { return num_frames() > 1 ? (num_frames() - 1) / fps : 0.0; }
};

// Reads a motion CSV with 7 + num_joints columns. Throws hdc::Error naming the file, the line
// (1-based) and the column (1-based) of the first bad value: wrong column count (Shape), a
// value that does not parse (Format), a non-finite value (NonFinite), a quaternion that is zero
// or not unit within 1e-3 (Format; it is then normalized exactly). An empty file is an error.
// Finite but absurd values are refused too (Format, the message gives the range): the root
// position |x|, |y|, |z| <= kMaxMotionPosition m, joint angles |q| <= kMaxMotionJoint rad (the
// quaternion is bounded by the unit check); fps must be in [1, 10000].
MotionClip read_motion_csv(const std::string& path, int num_joints, double fps = 30.0);
// The same from a stream; `source` names it in messages (used by read_motion_csv and the fuzzer).
MotionClip parse_motion_csv(std::istream& in, const std::string& source, int num_joints, double fps = 30.0);
// Writes a clip in the same schema (x,y,z,w quaternion order), full double precision.
void write_motion_csv(const std::string& path, const MotionClip& clip);

// One instant of a reference motion, sized for a model by ReferenceMotion::make_sample().
struct MotionSample {
  double time = 0;
  Eigen::Vector3d root_pos = Eigen::Vector3d::Zero();
  Eigen::Quaterniond root_quat = Eigen::Quaterniond::Identity();
  Eigen::Vector3d root_lin_vel = Eigen::Vector3d::Zero();  // world
  Eigen::Vector3d root_ang_vel = Eigen::Vector3d::Zero();  // world
  Eigen::VectorXd q, qd;
  Eigen::Matrix3Xd body_pos, body_vel;  // full body set, 3 x 23 for the H1, world frame
};

class ReferenceMotion {
 public:
  // Resamples `clip` to frames k·control_dt, k = 0 .. floor(duration / control_dt). Throws
  // hdc::Error(Format) naming the frame for a value outside the ranges above (a clip built in
  // code is checked like a file) or a duration above kMaxMotionSeconds.
  ReferenceMotion(const MotionClip& clip, std::shared_ptr<const RobotModel> model, double control_dt);
  // Convenience: read_motion_csv + resample at the model's spec control_dt.
  static ReferenceMotion load_csv(const std::string& path, std::shared_ptr<const RobotModel> model,
                                  double fps = 30.0);

  int num_frames() const noexcept { return static_cast<int>(frames_.size()); }
  double dt() const noexcept { return dt_; }
  double duration() const noexcept { return (num_frames() - 1) * dt_; }
  const MotionSample& frame(int k) const { return frames_[static_cast<std::size_t>(k)]; }
  const RobotModel& model() const noexcept { return *model_; }
  const std::shared_ptr<const RobotModel>& model_ptr() const noexcept { return model_; }

  MotionSample make_sample() const;
  // State at time t (clamped to [0, duration]): linear between control frames, slerp for the
  // root quaternion. No allocation when `out` comes from make_sample().
  void sample(double t, MotionSample& out) const noexcept;

 private:
  std::shared_ptr<const RobotModel> model_;
  double dt_;
  std::vector<MotionSample> frames_;
};

}  // namespace hdc
