// The H1 low-level adapter (h1_adapter.h).
#include "h1_adapter.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "hdc/error.h"

namespace hdc::h1 {

const char* phase_name(Phase p) noexcept {
  switch (p) {
    case Phase::ZeroTorque: return "zero_torque";
    case Phase::Blend: return "blend";
    case Phase::Control: return "control";
    case Phase::Damping: return "damping";
  }
  return "unknown";
}

namespace {

// Phase durations are compared with 1 ns of slack: tick times are sums of float periods.
constexpr double kTimeSlack = 1e-9;

SafetyLimits limits_for(const RobotSpec& spec, const AdapterConfig& c) {
  SafetyLimits l = safety_limits(spec);
  l.rate_max *= c.rate_scale;
  l.q_margin = c.q_margin;
  l.tilt_max = c.tilt_max;
  l.stale_timeout = c.stale_timeout;
  return l;
}

void check_config(const AdapterConfig& c) {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw Error(Status::InvalidArgument, std::string("h1 adapter: ") + name + " = " + std::to_string(v) +
                                               " must be finite and > 0");
  };
  positive(c.dt, "dt");
  positive(c.blend_s, "blend_s");
  positive(c.damping_kd, "damping_kd");
  positive(c.rate_scale, "rate_scale");
  if (!(c.zero_torque_s >= 0.0) || !std::isfinite(c.zero_torque_s))
    throw Error(Status::InvalidArgument, "h1 adapter: zero_torque_s must be finite and >= 0");
}

}  // namespace

H1Adapter::H1Adapter(std::shared_ptr<const RobotModel> model, Policy& policy, AdapterConfig config)
    : model_((check_config(config), std::move(model))),
      policy_(policy),
      config_(config),
      kin_(model_),
      safety_(limits_for(model_->spec(), config)),
      n_(model_->num_joints()),
      state_(model_->num_joints()) {
  const RobotSpec& spec = model_->spec();
  if (spec.sdk_num_motors != kNumMotors)
    throw Error(Status::InvalidArgument, "h1 adapter: robot spec " + spec.source + ": sdk.num_motors is " +
                                             std::to_string(spec.sdk_num_motors) + ", the H1 LowCmd has " +
                                             std::to_string(kNumMotors));
  bool weak[kNumMotors] = {};
  motor_.resize(static_cast<size_t>(n_));
  for (int j = 0; j < n_; ++j) {
    const JointSpec& js = spec.joints[static_cast<size_t>(j)];
    if (js.sdk_motor < 0 || js.sdk_motor >= kNumMotors)
      throw Error(Status::InvalidArgument, "h1 adapter: robot spec " + spec.source + ": joint " + js.name +
                                               " has no SDK motor (sdk_motor " + std::to_string(js.sdk_motor) + ")");
    motor_[static_cast<size_t>(j)] = js.sdk_motor;
    weak[js.sdk_motor] = js.weak_motor;
  }
  idle_ = make_low_cmd(weak);
  kp_ = spec.kp();
  kd_ = spec.kd();
  home_ = spec.home_q();
  blend_from_ = home_;
  target_ = home_;
  head_frame_ = model_->frame_index("head");
  // Default head position: where it is in the home pose.
  kin_.forward(spec.home_root_pos, spec.home_root_quat, home_);
  head_pos_ = head_frame_ >= 0 ? kin_.position(head_frame_) : spec.home_root_pos;
}

void H1Adapter::decode(const LowState& in, RobotState& out) noexcept {
  for (int j = 0; j < n_; ++j) {
    const MotorState& m = in.motor_state[motor_[static_cast<size_t>(j)]];
    out.q[j] = m.q;
    out.qd[j] = m.dq;
  }
  const float* qw = in.imu_state.quaternion;  // w, x, y, z
  out.imu_quat = Eigen::Quaterniond(qw[0], qw[1], qw[2], qw[3]);
  const double norm = out.imu_quat.norm();
  if (norm > 0.0 && std::isfinite(norm)) out.imu_quat.coeffs() /= norm;
  out.imu_gyro = Eigen::Vector3d(in.imu_state.gyroscope[0], in.imu_state.gyroscope[1], in.imu_state.gyroscope[2]);
  // Pelvis pose from the head position (SLAM, or the home default), the IMU orientation and q.
  if (head_frame_ >= 0 && out.q.allFinite() && out.imu_quat.coeffs().allFinite()) {
    kin_.root_pose_from(head_frame_, head_pos_, model_->imu_frame(), out.imu_quat, out.q, out.root_pos,
                        out.root_quat);
  }
}

void H1Adapter::enter(Phase p, double now) noexcept {
  phase_ = p;
  phase_start_ = now;
  phase_time_ = 0.0;
}

bool H1Adapter::reset() noexcept {
  if (phase_ != Phase::Damping) return false;
  if (!config_.auto_start) start_requested_ = false;
  phase_ = Phase::ZeroTorque;
  started_clock_ = false;  // the zero-torque time starts again at the next tick
  return true;
}

void H1Adapter::write_pd(LowCmd& cmd) const noexcept {
  for (int j = 0; j < n_; ++j) {
    MotorCmd& m = cmd.motor_cmd[motor_[static_cast<size_t>(j)]];
    m.q = static_cast<float>(target_[j]);
    m.dq = 0.0f;
    m.tau = 0.0f;
    m.kp = static_cast<float>(kp_[j]);
    m.kd = static_cast<float>(kd_[j]);
  }
}

void H1Adapter::write_damping(LowCmd& cmd) const noexcept {
  for (int j = 0; j < n_; ++j) {
    MotorCmd& m = cmd.motor_cmd[motor_[static_cast<size_t>(j)]];
    m.q = 0.0f;
    m.dq = 0.0f;
    m.tau = 0.0f;
    m.kp = 0.0f;
    m.kd = static_cast<float>(config_.damping_kd);
  }
}

bool H1Adapter::command_target(LowCmd& cmd, double now, TickReport& r) noexcept {
  r.safety |= safety_.filter_targets(target_, config_.dt);
  r.safety |= safety_.clamp_pd_target(target_, state_.q, state_.qd, kp_, kd_);
  if (safety_.latched()) {
    enter(Phase::Damping, now);
    return false;
  }
  write_pd(cmd);
  return true;
}

TickReport H1Adapter::tick(const LowState& in, double stamp, double now, LowCmd& cmd) noexcept {
  if (!started_clock_) {
    phase_start_ = now;
    started_clock_ = true;
  }
  phase_time_ = now - phase_start_;
  decode(in, state_);
  const Eigen::Vector3d g = gravity_in_body(state_.imu_quat);
  TickReport r;
  r.safety = safety_.check_state({state_.q, state_.qd, g, stamp}, now);
  cmd = idle_;

  switch (phase_) {
    case Phase::ZeroTorque: {
      // The monitor is latched (not armed) here; faults only hold off the start.
      const uint32_t faults = r.safety & kSafetyFaultMask & ~kSafetyNotArmed;
      if (safety_.cause() & kSafetyEstopRequest) {
        enter(Phase::Damping, now);
        break;
      }
      const bool go = (config_.auto_start || start_requested_) && phase_time_ + kTimeSlack >= config_.zero_torque_s;
      if (faults == 0 && go && safety_.arm(state_.q)) {
        r.safety = safety_.check_state({state_.q, state_.qd, g, stamp}, now);
        if (safety_.latched()) {
          enter(Phase::Damping, now);
          break;
        }
        blend_from_ = safety_.last_target();
        enter(Phase::Blend, now);
        // Fall through to the first blend command in this same tick.
      } else {
        break;
      }
    }
      [[fallthrough]];
    case Phase::Blend: {
      if (safety_.latched()) {
        enter(Phase::Damping, now);
        break;
      }
      const double s = std::min(1.0, (phase_time_ + kTimeSlack) / config_.blend_s);
      const double w = s * s * (3.0 - 2.0 * s);  // smoothstep: zero speed at both ends
      target_ = blend_from_ + w * (home_ - blend_from_);
      if (!command_target(cmd, now, r)) break;
      if (s >= 1.0) {
        if (policy_.reset(state_) == Status::Ok) {
          enter(Phase::Control, now);
        } else {
          safety_.request_estop();
          r.safety |= kSafetyEstopRequest | kSafetyEstopLatched;
          enter(Phase::Damping, now);
          cmd = idle_;
          write_damping(cmd);
        }
      }
      break;
    }
    case Phase::Control: {
      if (safety_.latched()) {
        enter(Phase::Damping, now);
        break;
      }
      r.policy_ran = true;
      if (policy_.act(state_, phase_time_, target_) != Status::Ok) {
        safety_.request_estop();
        r.safety |= kSafetyEstopRequest | kSafetyEstopLatched;
        enter(Phase::Damping, now);
        break;
      }
      if (!command_target(cmd, now, r)) break;
      break;
    }
    case Phase::Damping:
      break;
  }
  if (phase_ == Phase::Damping) {
    cmd = idle_;
    write_damping(cmd);
  }
  ++phase_ticks_[static_cast<int>(phase_)];
  r.phase = phase_;
  seal(cmd);
  return r;
}

}  // namespace hdc::h1
