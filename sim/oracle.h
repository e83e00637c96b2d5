// oracle.h — the privileged expert that tracks a reference motion in MuJoCo.
//
// The oracle is the teacher whose rollouts train HDC, so it acts exactly like a policy: every
// control tick it reads the simulator state (privileged: root pose and velocity, contacts are
// implicit in the model) and the reference at the time its action will act, and returns the
// joint-position targets. Nothing else reaches the robot: the adapter's PD turns targets into
// torques, τ = kp (a − q) − kd q̇ clipped to the effort limits, every sim step. No root forces.
//
// Control law (details and measurements in docs/oracle.md):
//   a = q_ref + τ_ff(ref) / kp − K · δx
//   τ_ff : floating-base inverse dynamics of the reference (gravity, Coriolis, inertia) with the
//          contact wrench split between the two soles, i.e. the joint torques that hold the
//          reference posture; dividing by kp expresses it as a target offset for the PD.
//   K    : discrete LQR gain of the closed PD loop over one control period (the map
//          x_k, a_k → x_{k+1} of `decimation` PD-clipped sim steps, linearized by central
//          differences about the home posture); δx = state − reference state in MuJoCo's
//          tangent space, root translation rotated into the robot's heading frame.
//   With latency: the state is first predicted `latency_steps` sim steps ahead by running the
//          nominal model on the targets still in flight (a Smith predictor).
// Construction does the linearization and the Riccati solve (~0.1–0.5 s); reset() and act()
// do not allocate. One Oracle per robot; it is not thread-safe, the mjModel may be shared.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <mujoco/mujoco.h>

#include "hdc/error.h"
#include "hdc/motion.h"
#include "reference_conditioner.h"
#include "state_estimator.h"

namespace hdc::sim {

struct OracleConfig {
  // The robot's facts come from its spec (robots/<name>/<name>.json) through the sim's
  // RobotConfig: oracle_config_for() in oracle_policy.h fills these.
  // The actuated joints in policy (URDF) order and their nominal PD gains.
  std::vector<std::string> joint_names;
  Eigen::VectorXd kp, kd;
  std::string root_body;
  // The two feet: body names and the sole centre in each body's frame (where the contact wrench
  // of the feed-forward is applied); the robot spec's "feet".
  std::string left_foot, right_foot;
  Eigen::Vector3d sole_offset = Eigen::Vector3d::Zero();
  // Linearization point: joint angles (URDF order) and pelvis height of the standing pose.
  Eigen::VectorXd home_q;
  double home_height = 0.0;
  int decimation = 4;       // sim steps per control tick
  int latency_steps = 0;    // control latency [sim steps] the predictor assumes (reset can change it)
  int max_latency_steps = 40;

  // LQR weights (per unit of tangent-space error; see docs/oracle.md for how they were chosen).
  double w_joint = 100.0;       // joint position [1/rad²]
  double w_joint_vel = 1.0;     // joint velocity
  double w_root_tilt = 2000.0;  // pelvis roll/pitch
  double w_root_height = 2000.0;
  double w_root_vel = 10.0;     // pelvis linear and roll/pitch angular velocity
  double r_action = 100.0;      // target deviation
  bool inertia_ff = true;       // include M q̈_ref in the feed-forward (else gravity/bias only)
  // Disturbance observer: the generalized force that makes the nominal model reproduce the
  // last control period's measured velocity change (mass/COM/gain/friction mismatch, torque
  // bias), low-passed with this time constant [s]; compensated in the feed-forward. 0 = off.
  double dob_time_constant = 0.1;

  // The reference conditioner (reference_conditioner.h) the oracle's owners (OraclePolicy, the
  // collection worker) run at every episode start; off = follow the raw reference exactly.
  bool condition_reference = true;
  ConditionerOptions conditioner;

  // The sensing oracle: feedback on a state estimate (state_estimator.h) from the joint encoders
  // and the IMU only, instead of the simulator's state; act() then takes a SensorReading. The
  // estimator's gain is designed for `estimator`'s noise (normally the episode's sensor noise);
  // the filter estimates the joints' disturbance, so dob_time_constant is not used.
  bool sensing = false;
  std::string imu_body;  // the body the IMU is fixed to (the robot spec's imu_body; sensing only)
  EstimatorOptions estimator;

  void validate() const;  // throws hdc::Error(InvalidArgument/Shape)
};

class Oracle {
 public:
  // Maps the joints by name and computes the LQR gain on `m` (nominal model). Throws
  // hdc::Error naming the missing joint/body, or Internal if the Riccati iteration fails.
  Oracle(const mjModel* m, const OracleConfig& config);
  ~Oracle();
  Oracle(const Oracle&) = delete;
  Oracle& operator=(const Oracle&) = delete;

  // Starts an episode: forgets the previous reference, the disturbance estimate and the targets
  // in flight, which are initialised to the current joint positions (as the adapter's reset
  // holds them). latency_steps >= 0 sets the control latency of this episode (privileged
  // knowledge of the simulator's latency queue), -1 keeps the configured one. Throws
  // hdc::Error(InvalidArgument) beyond max_latency_steps. A sensing oracle starts its estimate at
  // this state (the robot starts at rest in a known stance).
  void reset(const mjData* d, int latency_steps = -1);
  // The sim time offset of the reference that act() expects: (latency + decimation) sim steps.
  double lookahead() const noexcept { return model_->opt.timestep * (latency_ + cfg_.decimation); }
  int latency_steps() const noexcept { return latency_; }
  // One control tick: `ref` is the reference (hdc::MotionSample of hdc/motion.h) at the time
  // this action acts, sim time + lookahead(); the oracle reads root_pos, root_quat,
  // root_lin_vel, root_ang_vel (world) and q, qd (qd may be empty = zero). Writes the targets.
  // `m` must have the structure of the construction model (it may be a randomized copy; the
  // oracle uses its own nominal model for feed-forward and prediction). No allocation, no
  // throw: a model of another structure or a reference of the wrong size or with non-finite
  // values returns InvalidArgument / Shape / NonFinite and leaves `targets` untouched.
  Status act(const mjModel* m, const mjData* d, const MotionSample& ref, double* targets);
  // The sensing oracle's tick (config().sensing): the estimate is predicted over the last period
  // from the targets the latency queue applied, corrected with `y`, and the same control law acts
  // on it. State when the oracle is not a sensing one; otherwise as act() above.
  Status act(const SensorReading& y, const MotionSample& ref, double* targets);
  // The sensing oracle's current estimate (qpos, qvel), null for a privileged oracle.
  const mjData* estimate() const noexcept { return estimator_ ? est_ : nullptr; }
  const StateEstimator* estimator() const noexcept { return estimator_.get(); }

  const OracleConfig& config() const noexcept { return cfg_; }
  int num_joints() const noexcept { return nj_; }
  // LQR gain (num_joints × 2 nv) and the closed-loop spectral radius of the linear model.
  const Eigen::MatrixXd& gain() const noexcept { return K_; }
  double closed_loop_radius() const noexcept { return rho_; }
  // The last feed-forward torque and disturbance estimate (nv, generalized forces) — diagnostics.
  const Eigen::VectorXd& feedforward() const noexcept { return tau_ff_; }
  const Eigen::VectorXd& disturbance() const noexcept { return dist_; }

 private:
  void set_reference_state(const MotionSample& ref);
  void feedforward_torque();
  void pd_steps(mjData* d, const double* a, int steps) const;
  void linearize_and_solve();
  const double* commanded(long push) const { return cmd_.col(push % cmd_.cols()).data(); }
  void replay_last_period(mjData* out) const;
  void update_disturbance(const mjData* predicted);
  Status begin_tick(const MotionSample& ref);
  void control(const mjData* x_now, const MotionSample& ref, double* targets);

  OracleConfig cfg_;
  mjModel* model_ = nullptr;  // private nominal copy
  mjData* ref_ = nullptr;     // reference state, inverse dynamics
  mjData* pred_ = nullptr;    // state prediction
  mjData* prev_ = nullptr;    // the state at the previous tick (disturbance observer)
  mjData* est_ = nullptr;     // the sensing oracle's estimate
  std::unique_ptr<StateEstimator> estimator_;
  int nj_ = 0, nv_ = 0, nq_ = 0, root_dof_ = 0, root_qpos_ = 0, root_body_ = 0, foot_[2] = {0, 0};
  std::vector<int> qadr_, dadr_;
  Eigen::VectorXd effort_;
  Eigen::MatrixXd K_;
  double rho_ = 0.0;

  // workspaces
  Eigen::VectorXd qpos_ref_, qvel_ref_, qvel_prev_, qacc_ref_, tau_id_, tau_ff_, dx_, a_, dist_, resid_, dres_;
  Eigen::MatrixXd jac_, jact_root_;  // 12 × nv contact Jacobian; its root block
  Eigen::Matrix<double, 12, 12> wrench_w_;
  // Ring of the targets commanded per sim step (each tick pushes `decimation` copies): what the
  // latency queue applies next, and what it applied during the last period.
  Eigen::MatrixXd cmd_;
  long pushes_ = 0;
  int latency_ = 0;
  bool have_prev_ = false;
};

}  // namespace hdc::sim
