// hdc/robot_state.h — the measured state of a floating-base robot, as every adapter
// (MuJoCo, the H1 SDK) fills it and the observation builder reads it.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace hdc {

struct RobotState {
  Eigen::Vector3d root_pos = Eigen::Vector3d::Zero();                 // pelvis origin, world [m]
  Eigen::Quaterniond root_quat = Eigen::Quaterniond::Identity();      // pelvis orientation, world
  Eigen::VectorXd q;                                                  // joint positions, URDF order [rad]
  Eigen::VectorXd qd;                                                 // joint velocities [rad/s]
  Eigen::Vector3d imu_gyro = Eigen::Vector3d::Zero();                 // ω of the IMU body, in its own frame
  Eigen::Quaterniond imu_quat = Eigen::Quaterniond::Identity();       // IMU body orientation, world

  RobotState() = default;
  explicit RobotState(int num_joints) : q(Eigen::VectorXd::Zero(num_joints)), qd(Eigen::VectorXd::Zero(num_joints)) {}
};

}  // namespace hdc
