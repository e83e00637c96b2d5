// hdc/robot.h — the robot spec (robots/<name>/<name>.json): joints in policy order with limits,
// PD gains, home pose and SDK motor map; the tracked body sets; the extended (virtual) bodies;
// the IMU body; the feet; the URDF that carries the kinematic tree.
//
// The spec is plain data, loaded and validated once (hdc::Error names the file and the field).
// The kinematic tree itself comes from the URDF: see hdc/kinematics.h.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace hdc {

// The two goal body sets of docs/design.md. Values match hdc_body_set in capi/hdc.h.
enum class BodySet : int { ThreePoint = 0, Full = 1 };

inline const char* body_set_name(BodySet s) noexcept { return s == BodySet::ThreePoint ? "3point" : "full"; }

struct JointSpec {
  std::string name;          // URDF joint name
  double lower = 0, upper = 0;  // position limits [rad]
  double velocity = 0;       // |q̇| limit [rad/s]
  double effort = 0;         // |τ| limit [Nm]; PD torques are clipped to it
  double kp = 0, kd = 0;     // PD gains of τ = kp (a − q) − kd q̇
  double home = 0;           // home-pose angle [rad]
  int sdk_motor = -1;        // index in the vendor SDK's motor arrays (-1: none)
  bool weak_motor = false;   // SDK "weak motor" flag (H1: mode 0x01 instead of 0x0A)
};

// A virtual body rigidly attached to a link: p = R_parent · offset + p_parent, R = R_parent.
struct ExtendedBodySpec {
  std::string name;
  std::string parent;        // a URDF link
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};

// The two feet (optional section "feet"): the links that stand on the ground and the centre of
// the sole in each foot link's frame. The oracle (contact wrench of its feed-forward) and the
// motion generator (planted feet, support polygon) need them; the rest of the library does not.
struct FeetSpec {
  std::string left, right;   // URDF links
  Eigen::Vector3d sole_offset = Eigen::Vector3d::Zero();
};

struct RobotSpec {
  std::string robot;                      // e.g. "unitree_h1"
  std::string source;                     // the file it was loaded from ("" if parsed from text)
  std::string urdf_path;                  // resolved: relative paths are relative to the json's folder
  std::string root_body;                  // floating-base link (H1: pelvis); heading comes from it
  std::string imu_body;                   // link whose angular velocity and gravity are observed
  double control_dt = 0.02;               // policy period [s]
  double sim_dt = 0.005;                  // simulation / PD period [s]
  Eigen::Vector3d home_root_pos = Eigen::Vector3d::Zero();
  Eigen::Quaterniond home_root_quat = Eigen::Quaterniond::Identity();
  std::vector<JointSpec> joints;          // policy (= URDF DoF) order
  std::vector<ExtendedBodySpec> extended_bodies;
  std::vector<std::string> three_point;   // body set "3point"
  std::vector<std::string> full;          // body set "full"
  bool has_feet = false;                  // the spec has a "feet" section
  FeetSpec feet;                          // valid when has_feet
  int sdk_num_motors = 0;                 // length of the SDK motor arrays (0: no SDK map)
  std::vector<int> sdk_unused_motors;     // SDK slots no joint drives (H1: 9)

  // Reads and validates a spec file; throws hdc::Error (IO, Format) naming file and field.
  static RobotSpec load(const std::string& path);
  // Same from text; `source` names it in messages, `base_dir` resolves a relative "urdf".
  static RobotSpec parse(const std::string& json_text, const std::string& source, const std::string& base_dir);

  int num_joints() const noexcept { return static_cast<int>(joints.size()); }
  const std::vector<std::string>& bodies(BodySet s) const noexcept { return s == BodySet::ThreePoint ? three_point : full; }
  // Index of a joint by name, or -1.
  int joint_index(const std::string& name) const noexcept;
  Eigen::VectorXd home_q() const;
  Eigen::VectorXd kp() const;
  Eigen::VectorXd kd() const;
  Eigen::VectorXd effort_limit() const;
};

}  // namespace hdc
