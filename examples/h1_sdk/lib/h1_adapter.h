// h1_adapter.h — the H1 low-level adapter: LowState → RobotState (URDF order), the deployment
// phases, the safety layer, RobotState targets → LowCmd (SDK motor order, CRC sealed).
//
// Phases (one H1Adapter per robot, driven by one real-time thread):
//   ZeroTorque  all motors limp (kp = kd = 0, stop values) until the state is valid, at least
//               zero_torque_s passed and a start was requested (or auto_start);
//   Blend       PD from the measured pose to the home pose over blend_s (smoothstep);
//   Control     the policy's targets, through the safety layer, every tick;
//   Damping     kp 0, kd damping_kd on every joint, after any fault (latched: only reset()
//               leaves it, back to ZeroTorque).
// The adapter never talks to the network: a Transport (transport.h) moves the messages, so the
// whole control path runs in tests against a fake robot or MuJoCo. tick() does not allocate.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "h1_msgs.h"
#include "hdc/kinematics.h"
#include "hdc/policy.h"
#include "hdc/robot.h"
#include "hdc/robot_state.h"
#include "hdc/safety.h"

namespace hdc::h1 {

enum class Phase : int { ZeroTorque = 0, Blend = 1, Control = 2, Damping = 3 };
const char* phase_name(Phase p) noexcept;

struct AdapterConfig {
  double dt = 0.02;             // tick period [s] (rate-clamp step)
  double zero_torque_s = 1.0;   // least time limp before the blend may start [s]
  double blend_s = 3.0;         // duration of the blend to the home pose [s]
  double damping_kd = 8.0;      // kd of the damping phase (kp = 0)
  bool auto_start = true;       // false: the blend waits for request_start()
  // Safety (limits themselves come from the robot spec):
  double tilt_max = 0.8;        // [rad] between measured gravity and the IMU's −z
  double stale_timeout = 0.05;  // [s] largest age of the newest LowState
  double q_margin = 0.02;       // [rad] targets stay inside the URDF limits by this much
  double rate_scale = 1.0;      // rate clamp = rate_scale × the spec's velocity limit
};

// The Control phase runs an hdc::Policy (hdc/policy.h; the HDC controller, a hold-pose policy,
// ...): reset(state) when Control starts, act(state, t, target) every tick with t = seconds
// since Control started. A non-Ok status from either is a fault (e-stop latched → Damping);
// non-finite targets are held by the safety layer (not a fault).

// Holds the pose measured when Control started (for bring-up and tests).
class HoldPosePolicy final : public Policy {
 public:
  std::string name() const override { return "hold_pose"; }
  Status reset(const RobotState& state) override {
    pose_ = state.q;
    return Status::Ok;
  }
  Status act(const RobotState&, double, Eigen::Ref<Eigen::VectorXd> target) override {
    if (target.size() != pose_.size()) return Status::Shape;
    target = pose_;
    return Status::Ok;
  }

 private:
  Eigen::VectorXd pose_;
};

struct TickReport {
  Phase phase = Phase::ZeroTorque;  // phase after this tick
  uint32_t safety = 0;              // SafetyFlag bits of this tick
  bool policy_ran = false;
};

class H1Adapter {
 public:
  // Throws hdc::Error if the spec has no SDK map for kNumMotors motors, or a joint without a
  // motor, or the config is invalid.
  H1Adapter(std::shared_ptr<const RobotModel> model, Policy& policy, AdapterConfig config = {});

  // One control tick: `state` is the newest LowState, received at `stamp`; now is the current
  // time (same monotonic clock). Fills cmd (sealed with its CRC).
  TickReport tick(const LowState& state, double stamp, double now, LowCmd& cmd) noexcept;

  void request_start() noexcept { start_requested_ = true; }
  // Operator e-stop: latches the safety layer; the next tick goes to Damping.
  void request_estop() noexcept { safety_.request_estop(); }
  // Deliberate reset after a fault: Damping → ZeroTorque. false in any other phase.
  bool reset() noexcept;
  // Head position in the world (e.g. from LiDAR SLAM); the pelvis pose is estimated from it, the
  // IMU orientation and q. Until set, the home-pose head position is used.
  void set_head_position(const Eigen::Vector3d& head_world) noexcept { head_pos_ = head_world; }

  Phase phase() const noexcept { return phase_; }
  double phase_time() const noexcept { return phase_time_; }
  const RobotState& state() const noexcept { return state_; }
  const Eigen::VectorXd& target() const noexcept { return target_; }
  const SafetyMonitor& safety() const noexcept { return safety_; }
  const RobotModel& model() const noexcept { return *model_; }
  int motor_of_joint(int j) const noexcept { return motor_[static_cast<size_t>(j)]; }
  // Ticks spent in each phase (index = Phase).
  const uint64_t* phase_ticks() const noexcept { return phase_ticks_; }

  // LowState → RobotState (no checks; the safety layer judges the values).
  void decode(const LowState& in, RobotState& out) noexcept;

 private:
  void enter(Phase p, double now) noexcept;
  void write_pd(LowCmd& cmd) const noexcept;
  // Rate/limit/torque filters on target_, then the PD command; false (now in Damping) when
  // a filter latched the e-stop.
  bool command_target(LowCmd& cmd, double now, TickReport& r) noexcept;
  void write_damping(LowCmd& cmd) const noexcept;

  std::shared_ptr<const RobotModel> model_;
  Policy& policy_;
  AdapterConfig config_;
  Kinematics kin_;
  SafetyMonitor safety_;
  int n_;
  std::vector<int> motor_;  // joint → SDK motor
  LowCmd idle_;             // zero-torque template (modes, stop values, zeroed padding)
  Eigen::VectorXd kp_, kd_, home_, blend_from_, target_;
  RobotState state_;
  Eigen::Vector3d head_pos_;
  int head_frame_ = -1;
  Phase phase_ = Phase::ZeroTorque;
  double phase_start_ = 0.0, phase_time_ = 0.0;
  bool started_clock_ = false;
  bool start_requested_ = false;
  uint64_t phase_ticks_[4] = {0, 0, 0, 0};
};

}  // namespace hdc::h1
