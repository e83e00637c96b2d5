// state_estimator.h — the robot's floating-base state from what a robot senses: joint encoders
// (q, q̇) and the IMU (gyro, gravity direction), fused with the nominal MuJoCo model.
//
// A steady-state Kalman filter (the estimation half of LQG) around the standing posture:
//   prior      x⁻ = f(x̂_{k−1}, a)       one control period of the nominal model, run by the owner
//                                         (the oracle replays the targets its latency queue applied)
//   posterior  x̂  = x⁻ ⊕ L (y − h(x⁻))  y = [q, q̇, gyro, gravity, stance feet], h the same of x⁻
// The stance feet are leg kinematics as a measurement (as in legged-robot state estimation): each
// foot in stance stays at its foothold (sole position and orientation where it was at reset) and
// does not move (zero linear and angular velocity). They make the pelvis position, heading and
// velocity observable from the joint encoders, which the noisy IMU alone does not. Both feet are
// in stance: the oracle stands (the reference conditioner plants the feet); a stepping oracle
// would switch them with its contact schedule.
// L is the steady-state gain of the filter Riccati equation for the linearization (A, C) of the
// owner's period map and of h about home, with R the sensors' noise (the uniform law of
// obs_noise.h at `level`: variance (scale·level)²/3, plus a floor), the stance terms' slack, and
// Q the model's mismatch. The filter's state is the estimate and the footholds; reset() starts
// both at a known state (a robot that starts at rest in a known stance). Construction solves the
// Riccati equation (~0.1 s); reset/correct do not allocate. Not thread-safe; one per robot.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

#include "hdc/error.h"
#include "hdc/robot_state.h"
#include "hdc/rng.h"
#include "obs_noise.h"

namespace hdc::sim {

// What the robot's sensors read at one control tick.
struct SensorReading {
  Eigen::VectorXd q, qd;                             // joint encoders, spec order [rad, rad/s]
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();     // IMU angular velocity, IMU frame [rad/s]
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -1);  // unit gravity direction, IMU frame

  SensorReading() = default;
  explicit SensorReading(int num_joints) : q(Eigen::VectorXd::Zero(num_joints)), qd(Eigen::VectorXd::Zero(num_joints)) {}
  // The exact reading of a robot state (the simulator's truth); sizes must match. No allocation.
  void read(const RobotState& s) noexcept;
};

// The observation-noise law of obs_noise.h on the readings themselves: x += U(−1, 1)·scale·level
// for q (dof_pos), q̇ (dof_vel), gyro (ang_vel) and gravity, drawn in that order. The network's
// observation of these terms is the reading itself, so a policy fed a noised reading sees
// exactly what ObservationNoise would have added.
struct SensorNoise {
  ObservationNoiseScales scales;
  double level = 0;
  void apply(SensorReading& r, Rng& rng) const noexcept;
};

struct EstimatorOptions {
  // Sensor noise the gain is designed for (normally the episode's SensorNoise).
  ObservationNoiseScales scales;
  double level = 0;
  // Standard deviations floored into R: what the sensors and h get wrong even without noise.
  double q_floor = 1e-3, qd_floor = 1e-2, gyro_floor = 1e-2, gravity_floor = 2e-3;
  // The stance feet's slack: sole position [m], orientation [rad], linear [m/s] and angular
  // [rad/s] velocity (slip, contact softness). The orientation terms are loose: a foot that rocks
  // onto its heel or toe breaks "the sole stays flat", and a tight one dragged the pelvis tilt
  // estimate with it.
  double foot_pos_std = 1e-2, foot_rot_std = 0.5, foot_vel_std = 0.3, foot_ang_vel_std = 3.0;
  // Process noise per control period (Q): position and velocity mismatch of the nominal model
  // (mass, gains, friction, pushes), joints and the pelvis.
  // Small: the mismatch is mostly modelled as input noise below.
  double joint_pos_std = 1e-4, joint_vel_std = 1e-2, root_pos_std = 1e-4, root_vel_std = 1e-2;
  // Noise on the joint targets as the robot executes them [rad per control period], through B.
  double input_std = 2.0;
  // The disturbance on each joint (a generalized force the nominal model lacks: mass, COM, gain
  // and friction mismatch, torque bias) is part of the state, a random walk of this step per
  // control period [N m]; 0: not estimated.
  double disturbance_std = 0.5;
  void validate() const;  // throws hdc::Error(InvalidArgument) naming the field
};

// Where the estimator finds the robot in the nominal model.
struct EstimatorModel {
  std::vector<int> qadr, dadr;  // the joints' qpos / dof addresses, spec order
  int root_dof = 0;             // the free joint's first dof
  int imu_body = -1;            // the body the IMU is fixed to
  int feet[2] = {-1, -1};       // the foot bodies
  Eigen::Vector3d sole_offset = Eigen::Vector3d::Zero();  // sole centre in each foot's frame
};

class StateEstimator {
 public:
  // `m`: the nominal model; `home`: the standing state to linearize at (qpos, qvel valid); `A`: the
  // 2nv × 2nv tangent-space map of one control period of the owner's prediction at home, `B` its
  // 2nv × joints map from the joint targets and `G` from a generalized force on each joint. Throws
  // hdc::Error(InvalidArgument) for bad options or ids, Shape for A, Internal if the Riccati
  // iteration does not converge.
  StateEstimator(const mjModel* m, const mjData* home, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                 const Eigen::MatrixXd& G, const EstimatorModel& where, const EstimatorOptions& options);
  StateEstimator(const StateEstimator&) = delete;
  StateEstimator& operator=(const StateEstimator&) = delete;

  // Starts an episode at the state in `d` (qpos, qvel): its feet become the footholds, the
  // disturbance estimate is zero. No allocation.
  void reset(mjData* d) noexcept;
  // Corrects the prior in `d` (qpos, qvel) in place into the posterior with reading `y`; returns
  // Shape for a reading of the wrong size, NonFinite for non-finite values (d untouched).
  Status correct(mjData* d, const SensorReading& y) noexcept;
  // The estimated disturbance on each joint [N m], spec order (the owner's model applies it).
  const Eigen::VectorXd& disturbance() const noexcept { return dist_; }
  // The last correction L (y − h(x⁻)): tangent space (2 nv: positions, velocities), then the
  // disturbance (joints).
  const Eigen::VectorXd& correction() const noexcept { return dx_; }
  const Eigen::MatrixXd& gain() const noexcept { return L_; }  // (2nv + joints) × measurement_size()
  // q, q̇ (2 × joints), gyro, gravity (6), per foot position, orientation, linear and angular velocity (24).
  int measurement_size() const noexcept { return ny_; }
  // The spectral radius of the linear error dynamics (I − L C) A of the state and disturbance
  // (< 1: the filter converges; a disturbance with zero step stays at 1).
  double radius() const noexcept { return radius_; }

 private:
  // h(x) − y_stance for the state in d, stacked as the measurement (runs kinematics on d).
  void measure(mjData* d, Eigen::Ref<Eigen::VectorXd> out) const noexcept;

  const mjModel* m_;
  EstimatorModel w_;
  int nv_ = 0, nj_ = 0, ny_ = 0;
  double radius_ = 0;
  Eigen::MatrixXd L_;
  Eigen::VectorXd y_, h_, dx_, dist_;
  Eigen::Vector3d hold_pos_[2];
  Eigen::Quaterniond hold_rot_[2];
};

}  // namespace hdc::sim
