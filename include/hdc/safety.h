// hdc/safety.h — the safety layer every robot adapter (H1 SDK, MuJoCo, ...) can put between a
// policy and the motors.
//
// One SafetyMonitor per robot (not shared between threads). Per control tick the adapter calls
//   check_state(input, now)          measured state: non-finite / invalid values, tilt, staleness
//   filter_targets(target, dt)       joint targets: non-finite → hold, position clamp, rate clamp
//   clamp_pd_target(...) or clamp_torque(...)   torque limit, for position- or torque-driven motors
// Each call returns the SafetyFlag bits of what it did or found, so callers can log them
// (safety_flags_str() formats them without allocating). Clamps only modify the command; faults
// (kSafetyFaultMask) latch the emergency stop. While latched every call reports
// kSafetyEstopLatched and the adapter must run its safe action (e.g. motor damping); only a
// deliberate arm() clears the latch. A new monitor starts latched ("not armed"): arm() with the
// measured joint positions also seeds the rate clamp.
//
// Limits come from arrays (the robot spec); nothing here knows a particular robot.
// After construction no call allocates: inputs and outputs are Eigen::Ref views.
#pragma once

#include <cstddef>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace hdc {

// Bits of the value every SafetyMonitor call returns.
enum SafetyFlag : uint32_t {
  kSafetyOk = 0,
  // Command modifications (not faults):
  kSafetyTargetNonFinite = 1u << 0,  // a target was NaN/Inf: that joint holds its last safe target
  kSafetyPositionClamp = 1u << 1,    // a target was clamped into [q_min, q_max]
  kSafetyRateClamp = 1u << 2,        // a target step was clamped to rate_max·dt
  kSafetyTorqueClamp = 1u << 3,      // a torque (or PD target) was clamped to ±tau_max
  // Faults (latch the emergency stop):
  kSafetyStateInvalid = 1u << 8,     // measured state non-finite or physically impossible
  kSafetyTilt = 1u << 9,             // gravity in the IMU frame beyond tilt_max from straight down
  kSafetyStale = 1u << 10,           // input older than stale_timeout (or its time stamp went back)
  kSafetyEstopRequest = 1u << 11,    // somebody called request_estop()
  kSafetyNotArmed = 1u << 12,        // a new monitor: arm() has not been called yet
  // State:
  kSafetyEstopLatched = 1u << 16,    // the emergency stop is latched (not armed)
};

constexpr uint32_t kSafetyClampMask =
    kSafetyTargetNonFinite | kSafetyPositionClamp | kSafetyRateClamp | kSafetyTorqueClamp;
constexpr uint32_t kSafetyFaultMask =
    kSafetyStateInvalid | kSafetyTilt | kSafetyStale | kSafetyEstopRequest | kSafetyNotArmed;

// Static name of one flag ("position_clamp", ...); "unknown" for anything else.
const char* safety_flag_name(uint32_t flag) noexcept;
// Writes the set flags as "a|b|c" ("ok" if none) into buf (always NUL-terminated when size > 0,
// truncated if too small). Returns the length the full string needs (like snprintf).
size_t safety_flags_str(uint32_t flags, char* buf, size_t size) noexcept;

struct RobotSpec;  // hdc/robot.h

struct SafetyLimits {
  Eigen::VectorXd q_min, q_max;  // joint position limits [rad] (URDF order)
  Eigen::VectorXd rate_max;      // largest target speed [rad/s]; empty = no rate clamp
  Eigen::VectorXd tau_max;       // torque limits [Nm] (> 0); empty = no torque clamp
  double q_margin = 0.0;         // targets stay this far inside [q_min, q_max] [rad]
  double tilt_max = 0.8;         // largest angle between measured gravity and IMU −z [rad]
  double stale_timeout = 0.1;    // largest age of the input (now − stamp) [s]
};

// Limits of a robot spec: q_min/q_max = the joints' lower/upper, rate_max = velocity limits,
// tau_max = effort limits (other fields keep their defaults). Throws hdc::Error if they are
// inconsistent (as the SafetyMonitor constructor would).
SafetyLimits safety_limits(const RobotSpec& spec);

// What the adapter measured, in the layout of RobotState (views; no copies).
struct SafetyInput {
  Eigen::Ref<const Eigen::VectorXd> q;
  Eigen::Ref<const Eigen::VectorXd> qd;
  Eigen::Ref<const Eigen::Vector3d> gravity_imu;  // gravity direction (unit) in the IMU frame
  double stamp;                                    // when the state was measured/received [s]
};

// Gravity direction (0,0,−1) expressed in a body frame with world orientation q (w,x,y,z).
inline Eigen::Vector3d gravity_in_body(const Eigen::Quaterniond& q) noexcept {
  return q.conjugate() * Eigen::Vector3d(0.0, 0.0, -1.0);
}

// Running totals, for logs and tests.
struct SafetyCounters {
  uint64_t target_nonfinite = 0, position_clamps = 0, rate_clamps = 0, torque_clamps = 0;
  uint64_t faults = 0;  // calls that found at least one fault
};

class SafetyMonitor {
 public:
  // Throws hdc::Error (InvalidArgument) naming the field if the limits are inconsistent
  // (sizes, q_min > q_max − 2·margin, non-positive rates/torques/timeouts, non-finite values).
  explicit SafetyMonitor(SafetyLimits limits);

  const SafetyLimits& limits() const noexcept { return limits_; }
  int num_joints() const noexcept { return static_cast<int>(limits_.q_min.size()); }

  // Clears the latch and seeds the rate clamp with q_measured (clamped into the limits).
  // Returns false (and stays latched) if q_measured has the wrong size or is not finite.
  bool arm(const Eigen::Ref<const Eigen::VectorXd>& q_measured) noexcept;
  // Latches the emergency stop (cause() then includes kSafetyEstopRequest).
  void request_estop() noexcept;
  bool latched() const noexcept { return latched_; }
  // The fault bits that caused the current latch (0 if not latched; kSafetyNotArmed for a
  // fresh monitor).
  uint32_t cause() const noexcept { return cause_; }
  const SafetyCounters& counters() const noexcept { return counters_; }

  // Checks the measured state at time now (same clock as input.stamp). Faults latch.
  uint32_t check_state(const SafetyInput& input, double now) noexcept;

  // In place: non-finite entries → last safe target; clamp into [q_min + margin, q_max − margin];
  // clamp |target − last| ≤ rate_max·dt. The result becomes the last safe target.
  // dt <= 0 or non-finite disables the rate clamp for this call. Wrong size: nothing is changed
  // and kSafetyStateInvalid is returned (and latched).
  uint32_t filter_targets(Eigen::Ref<Eigen::VectorXd> target, double dt) noexcept;

  // For motors that run τ = kp (target − q) − kd q̇ themselves: moves each target so that the
  // predicted torque stays within ±tau_max (joints with kp <= 0 are left alone), then back into
  // the position limits (they win). The result becomes the last safe target.
  uint32_t clamp_pd_target(Eigen::Ref<Eigen::VectorXd> target, const Eigen::Ref<const Eigen::VectorXd>& q,
                           const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& kp,
                           const Eigen::Ref<const Eigen::VectorXd>& kd) noexcept;
  // For torque-driven actuators: clamps τ to ±tau_max; non-finite entries become 0.
  uint32_t clamp_torque(Eigen::Ref<Eigen::VectorXd> tau) noexcept;

  // The last safe target (what filter_targets returned last, or the arm() pose).
  const Eigen::VectorXd& last_target() const noexcept { return last_target_; }

 private:
  uint32_t latch(uint32_t faults) noexcept;
  uint32_t finish(uint32_t flags) noexcept;

  SafetyLimits limits_;
  Eigen::VectorXd lo_, hi_;  // q_min + margin, q_max − margin
  Eigen::VectorXd last_target_;
  double last_stamp_ = 0.0;
  bool have_stamp_ = false;
  bool latched_ = true;
  uint32_t cause_ = kSafetyNotArmed;
  SafetyCounters counters_;
};

}  // namespace hdc
