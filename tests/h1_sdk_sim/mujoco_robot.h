// mujoco_robot.h — the H1 in MuJoCo behind the SDK's message interface: it produces LowState
// (motor order, IMU quaternion w,x,y,z and gyro of the torso IMU) and consumes LowCmd with the
// motor-side law τ = kp (q_cmd − q) + kd (dq_cmd − dq) + tau (stop values switch a term off),
// clipped to the effort limits, every 5 ms sim step. It checks each command's CRC and drops bad
// ones, as the robot does. An optional gantry (a spring-damper harness on the pelvis) stands in
// for the support frame a real H1 hangs in during bring-up.
#pragma once

#include <memory>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <mujoco/mujoco.h>

#include "h1_msgs.h"
#include "hdc/robot.h"
#include "sim.h"
#include "transport.h"

namespace hdc::h1 {

class MujocoRobot final : public Transport {
 public:
  MujocoRobot(std::shared_ptr<const sim::SimModel> model, const RobotSpec& spec);
  ~MujocoRobot() override;
  MujocoRobot(const MujocoRobot&) = delete;
  MujocoRobot& operator=(const MujocoRobot&) = delete;

  // Places the robot (at rest); the gantry holds this root pose.
  void reset(const Eigen::Vector3d& root_pos, const Eigen::Quaterniond& root_quat, const Eigen::VectorXd& q);
  bool receive(LowState& state, double& stamp) override;
  bool send(const LowCmd& cmd) override;
  // Simulates dt seconds under the last accepted command.
  void advance(double dt);

  double time() const noexcept { return data_->time; }
  const mjData* data() const noexcept { return data_; }
  Eigen::Vector3d root_pos() const;
  Eigen::Quaterniond root_quat() const;
  // The "SLAM" head position: 0.75 m along the pelvis z axis (the spec's head body).
  Eigen::Vector3d head_position() const;
  double joint_q(int joint) const;
  double joint_qd(int joint) const;

  bool gantry = true;
  Eigen::Vector3d gantry_pos = Eigen::Vector3d::Zero();
  Eigen::Quaterniond gantry_quat = Eigen::Quaterniond::Identity();
  uint64_t accepted = 0, bad_crc = 0;
  Eigen::VectorXd last_torque;  // per joint, last sim step

 private:
  void apply_gantry();
  void fill_state();

  std::shared_ptr<const sim::SimModel> base_;
  mjData* data_ = nullptr;
  std::vector<int> motor_;  // joint → SDK motor
  Eigen::VectorXd effort_;
  Eigen::Vector3d head_offset_ = Eigen::Vector3d(0.0, 0.0, 0.75);
  LowCmd cmd_{};
  bool have_cmd_ = false;
  LowState state_{};
};

}  // namespace hdc::h1
