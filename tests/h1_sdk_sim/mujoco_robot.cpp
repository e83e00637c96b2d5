// The H1 in MuJoCo behind LowState / LowCmd (mujoco_robot.h).
#include "mujoco_robot.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "hdc/error.h"

namespace hdc::h1 {

MujocoRobot::MujocoRobot(std::shared_ptr<const sim::SimModel> model, const RobotSpec& spec)
    : base_(std::move(model)) {
  const int n = base_->num_joints();
  if (spec.num_joints() != n) throw Error(Status::Shape, "mujoco robot: spec and scene joint counts differ");
  data_ = mj_makeData(base_->model());
  motor_.resize(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) motor_[static_cast<size_t>(j)] = spec.joints[static_cast<size_t>(j)].sdk_motor;
  effort_ = spec.effort_limit();
  last_torque = Eigen::VectorXd::Zero(n);
  for (const ExtendedBodySpec& e : spec.extended_bodies)
    if (e.name == "head") head_offset_ = e.offset;
  std::memset(&cmd_, 0, sizeof cmd_);
  std::memset(&state_, 0, sizeof state_);
}

MujocoRobot::~MujocoRobot() { mj_deleteData(data_); }

void MujocoRobot::reset(const Eigen::Vector3d& root_pos, const Eigen::Quaterniond& root_quat, const Eigen::VectorXd& q) {
  const mjModel* m = base_->model();
  mj_resetData(m, data_);
  double* qpos = data_->qpos + base_->root_qpos_adr();
  for (int i = 0; i < 3; ++i) qpos[i] = root_pos[i];
  qpos[3] = root_quat.w();
  qpos[4] = root_quat.x();
  qpos[5] = root_quat.y();
  qpos[6] = root_quat.z();
  for (int j = 0; j < base_->num_joints(); ++j) data_->qpos[base_->joint_qpos_adr()[static_cast<size_t>(j)]] = q[j];
  mj_forward(m, data_);
  gantry_pos = root_pos;
  gantry_quat = root_quat;
  have_cmd_ = false;
  fill_state();
}

Eigen::Vector3d MujocoRobot::root_pos() const {
  const double* p = data_->qpos + base_->root_qpos_adr();
  return Eigen::Vector3d(p[0], p[1], p[2]);
}

Eigen::Quaterniond MujocoRobot::root_quat() const {
  const double* p = data_->qpos + base_->root_qpos_adr();
  return Eigen::Quaterniond(p[3], p[4], p[5], p[6]).normalized();
}

Eigen::Vector3d MujocoRobot::head_position() const { return root_pos() + root_quat() * head_offset_; }

double MujocoRobot::joint_q(int j) const { return data_->qpos[base_->joint_qpos_adr()[static_cast<size_t>(j)]]; }
double MujocoRobot::joint_qd(int j) const { return data_->qvel[base_->joint_dof_adr()[static_cast<size_t>(j)]]; }

void MujocoRobot::fill_state() {
  for (int j = 0; j < base_->num_joints(); ++j) {
    MotorState& ms = state_.motor_state[motor_[static_cast<size_t>(j)]];
    ms.q = static_cast<float>(joint_q(j));
    ms.dq = static_cast<float>(joint_qd(j));
    ms.tau_est = static_cast<float>(last_torque[j]);
  }
  const mjModel* m = base_->model();
  const int imu = base_->imu_body_id();
  const double* iq = data_->xquat + 4 * imu;  // MuJoCo quaternions are w,x,y,z like the SDK's
  for (int i = 0; i < 4; ++i) state_.imu_state.quaternion[i] = static_cast<float>(iq[i]);
  mjtNum vel[6];
  mj_objectVelocity(m, data_, mjOBJ_BODY, imu, vel, 1);  // [angular; linear] in the body frame
  for (int i = 0; i < 3; ++i) state_.imu_state.gyroscope[i] = static_cast<float>(vel[i]);
  ++state_.tick;
}

bool MujocoRobot::receive(LowState& state, double& stamp) {
  state = state_;
  stamp = data_->time;
  return true;
}

bool MujocoRobot::send(const LowCmd& cmd) {
  if (low_cmd_crc(cmd) != cmd.crc) {
    ++bad_crc;
    return false;
  }
  cmd_ = cmd;
  have_cmd_ = true;
  ++accepted;
  return true;
}

void MujocoRobot::apply_gantry() {
  double* f = data_->xfrc_applied + 6 * base_->root_body_id();
  std::fill(f, f + 6, 0.0);
  if (!gantry) return;
  // A stiff harness: ~2.5 cm sag under the robot's weight. The damping stays small against the
  // pelvis's own inertia (limp joints in zero torque), or the explicit 5 ms step goes unstable.
  const double kp_lin = 20000.0, kd_lin = 1000.0, kp_rot = 500.0, kd_rot = 5.0;
  const double* v = data_->qvel + base_->root_dof_adr();  // free joint: linear (world), angular (local)
  const Eigen::Vector3d force = kp_lin * (gantry_pos - root_pos()) - kd_lin * Eigen::Vector3d(v[0], v[1], v[2]);
  const Eigen::Quaterniond r = root_quat();
  Eigen::AngleAxisd err(gantry_quat * r.conjugate());
  const Eigen::Vector3d w_world = r * Eigen::Vector3d(v[3], v[4], v[5]);
  const Eigen::Vector3d torque = kp_rot * err.angle() * err.axis() - kd_rot * w_world;
  for (int i = 0; i < 3; ++i) {
    f[i] = force[i];
    f[3 + i] = torque[i];
  }
}

void MujocoRobot::advance(double dt) {
  const mjModel* m = base_->model();
  const int steps = std::max(1, static_cast<int>(std::lround(dt / m->opt.timestep)));
  for (int s = 0; s < steps; ++s) {
    for (int j = 0; j < base_->num_joints(); ++j) {
      double tau = 0.0;
      if (have_cmd_) {
        const MotorCmd& c = cmd_.motor_cmd[motor_[static_cast<size_t>(j)]];
        tau = c.tau;
        if (c.q != kPosStop) tau += c.kp * (c.q - joint_q(j));
        if (c.dq != kVelStop) tau += c.kd * (c.dq - joint_qd(j));
      }
      tau = std::clamp(tau, -effort_[j], effort_[j]);
      last_torque[j] = tau;
      const int act = base_->joint_actuator()[static_cast<size_t>(j)];
      if (act >= 0) data_->ctrl[act] = tau;
      else data_->qfrc_applied[base_->joint_dof_adr()[static_cast<size_t>(j)]] = tau;
    }
    apply_gantry();
    mj_step(m, data_);
  }
  fill_state();
}

}  // namespace hdc::h1
