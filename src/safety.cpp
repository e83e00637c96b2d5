// The safety layer (hdc/safety.h): validation at construction, allocation-free checks per tick.
#include "hdc/safety.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>

#include "hdc/error.h"
#include "hdc/robot.h"

namespace hdc {

namespace {

constexpr double kPi = 3.14159265358979323846;

struct FlagName {
  uint32_t flag;
  const char* name;
};
constexpr FlagName kFlagNames[] = {
    {kSafetyTargetNonFinite, "target_nonfinite"}, {kSafetyPositionClamp, "position_clamp"},
    {kSafetyRateClamp, "rate_clamp"},             {kSafetyTorqueClamp, "torque_clamp"},
    {kSafetyStateInvalid, "state_invalid"},       {kSafetyTilt, "tilt"},
    {kSafetyStale, "stale"},                      {kSafetyEstopRequest, "estop_request"},
    {kSafetyNotArmed, "not_armed"},               {kSafetyEstopLatched, "estop_latched"},
};

void check_vector(const Eigen::VectorXd& v, Eigen::Index n, const char* field, bool positive) {
  if (v.size() != n)
    throw Error(Status::InvalidArgument, std::string("safety limits: ") + field + " has " +
                                             std::to_string(v.size()) + " entries, q_min has " +
                                             std::to_string(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(v[i]) || (positive && !(v[i] > 0.0)))
      throw Error(Status::InvalidArgument, std::string("safety limits: ") + field + "[" + std::to_string(i) +
                                               "] = " + std::to_string(v[i]) +
                                               (positive ? " must be finite and > 0" : " must be finite"));
  }
}

bool all_finite(const Eigen::Ref<const Eigen::VectorXd>& v) noexcept { return v.allFinite(); }

}  // namespace

const char* safety_flag_name(uint32_t flag) noexcept {
  for (const FlagName& f : kFlagNames)
    if (f.flag == flag) return f.name;
  return "unknown";
}

size_t safety_flags_str(uint32_t flags, char* buf, size_t size) noexcept {
  size_t len = 0;
  auto put = [&](const char* s) {
    const size_t n = std::strlen(s);
    for (size_t i = 0; i < n; ++i, ++len)
      if (len + 1 < size) buf[len] = s[i];
  };
  if (flags == 0) put("ok");
  uint32_t rest = flags;
  for (const FlagName& f : kFlagNames) {
    if (!(flags & f.flag)) continue;
    if (rest != flags) put("|");
    put(f.name);
    rest &= ~f.flag;
  }
  if (rest != 0) {
    if (rest != flags) put("|");
    put("unknown");
  }
  if (size > 0) buf[std::min(len, size - 1)] = '\0';
  return len;
}

SafetyLimits safety_limits(const RobotSpec& spec) {
  const Eigen::Index n = spec.num_joints();
  SafetyLimits l;
  l.q_min.resize(n);
  l.q_max.resize(n);
  l.rate_max.resize(n);
  l.tau_max.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const JointSpec& j = spec.joints[static_cast<size_t>(i)];
    l.q_min[i] = j.lower;
    l.q_max[i] = j.upper;
    l.rate_max[i] = j.velocity;
    l.tau_max[i] = j.effort;
  }
  try {
    SafetyMonitor check(l);
  } catch (const Error& e) {
    throw Error(e.status(), "robot spec " + spec.source + ": " + e.what());
  }
  return l;
}

SafetyMonitor::SafetyMonitor(SafetyLimits limits) : limits_(std::move(limits)) {
  const Eigen::Index n = limits_.q_min.size();
  if (n < 1) throw Error(Status::InvalidArgument, "safety limits: q_min is empty");
  check_vector(limits_.q_min, n, "q_min", false);
  check_vector(limits_.q_max, n, "q_max", false);
  if (limits_.rate_max.size() != 0) check_vector(limits_.rate_max, n, "rate_max", true);
  if (limits_.tau_max.size() != 0) check_vector(limits_.tau_max, n, "tau_max", true);
  if (!std::isfinite(limits_.q_margin) || limits_.q_margin < 0.0)
    throw Error(Status::InvalidArgument,
                "safety limits: q_margin = " + std::to_string(limits_.q_margin) + " must be finite and >= 0");
  for (Eigen::Index i = 0; i < n; ++i)
    if (limits_.q_min[i] + 2.0 * limits_.q_margin > limits_.q_max[i])
      throw Error(Status::InvalidArgument, "safety limits: joint " + std::to_string(i) + ": q_min " +
                                               std::to_string(limits_.q_min[i]) + " + 2·q_margin exceeds q_max " +
                                               std::to_string(limits_.q_max[i]));
  if (!(limits_.tilt_max > 0.0 && limits_.tilt_max <= kPi))
    throw Error(Status::InvalidArgument,
                "safety limits: tilt_max = " + std::to_string(limits_.tilt_max) + " must be in (0, pi]");
  if (!(limits_.stale_timeout > 0.0 && std::isfinite(limits_.stale_timeout)))
    throw Error(Status::InvalidArgument,
                "safety limits: stale_timeout = " + std::to_string(limits_.stale_timeout) + " must be finite and > 0");
  lo_ = limits_.q_min.array() + limits_.q_margin;
  hi_ = limits_.q_max.array() - limits_.q_margin;
  last_target_ = 0.5 * (lo_ + hi_);
}

bool SafetyMonitor::arm(const Eigen::Ref<const Eigen::VectorXd>& q_measured) noexcept {
  if (q_measured.size() != lo_.size() || !all_finite(q_measured)) return false;
  last_target_ = q_measured.cwiseMax(lo_).cwiseMin(hi_);
  latched_ = false;
  cause_ = 0;
  have_stamp_ = false;  // the watchdog restarts with the next input
  return true;
}

void SafetyMonitor::request_estop() noexcept { latch(kSafetyEstopRequest); }

uint32_t SafetyMonitor::latch(uint32_t faults) noexcept {
  if (faults != 0) {
    ++counters_.faults;
    latched_ = true;
    cause_ |= faults;
  }
  return faults;
}

uint32_t SafetyMonitor::finish(uint32_t flags) noexcept {
  latch(flags & kSafetyFaultMask);
  return latched_ ? (flags | kSafetyEstopLatched) : flags;
}

uint32_t SafetyMonitor::check_state(const SafetyInput& in, double now) noexcept {
  uint32_t flags = 0;
  const Eigen::Index n = lo_.size();
  if (in.q.size() != n || in.qd.size() != n || !all_finite(in.q) || !all_finite(in.qd) ||
      !in.gravity_imu.allFinite()) {
    flags |= kSafetyStateInvalid;
  } else {
    // A gravity direction far from unit length is a broken estimate, not a tilt.
    const double norm = in.gravity_imu.norm();
    if (!(norm > 0.5 && norm < 1.5)) {
      flags |= kSafetyStateInvalid;
    } else {
      const double cos_tilt = std::clamp(-in.gravity_imu.z() / norm, -1.0, 1.0);
      if (std::acos(cos_tilt) > limits_.tilt_max) flags |= kSafetyTilt;
    }
  }
  // Watchdog: the input must be recent, not from the future and never older than the last one.
  if (!std::isfinite(in.stamp) || !std::isfinite(now) || now - in.stamp > limits_.stale_timeout ||
      in.stamp - now > limits_.stale_timeout || (have_stamp_ && in.stamp < last_stamp_)) {
    flags |= kSafetyStale;
  } else {
    last_stamp_ = in.stamp;
    have_stamp_ = true;
  }
  return finish(flags);
}

uint32_t SafetyMonitor::filter_targets(Eigen::Ref<Eigen::VectorXd> target, double dt) noexcept {
  const Eigen::Index n = lo_.size();
  if (target.size() != n) return finish(kSafetyStateInvalid);
  uint32_t flags = 0;
  const bool rate = limits_.rate_max.size() == n && dt > 0.0 && std::isfinite(dt);
  for (Eigen::Index i = 0; i < n; ++i) {
    double t = target[i];
    if (!std::isfinite(t)) {
      t = last_target_[i];
      flags |= kSafetyTargetNonFinite;
      ++counters_.target_nonfinite;
    }
    if (t < lo_[i] || t > hi_[i]) {
      t = std::min(std::max(t, lo_[i]), hi_[i]);
      flags |= kSafetyPositionClamp;
      ++counters_.position_clamps;
    }
    if (rate) {
      // last_target_ is inside [lo, hi], so the rate clamp keeps t inside too.
      const double step = limits_.rate_max[i] * dt;
      const double d = t - last_target_[i];
      if (d > step || d < -step) {
        t = last_target_[i] + (d > 0.0 ? step : -step);
        flags |= kSafetyRateClamp;
        ++counters_.rate_clamps;
      }
    }
    target[i] = t;
    last_target_[i] = t;
  }
  return finish(flags);
}

uint32_t SafetyMonitor::clamp_pd_target(Eigen::Ref<Eigen::VectorXd> target, const Eigen::Ref<const Eigen::VectorXd>& q,
                                        const Eigen::Ref<const Eigen::VectorXd>& qd,
                                        const Eigen::Ref<const Eigen::VectorXd>& kp,
                                        const Eigen::Ref<const Eigen::VectorXd>& kd) noexcept {
  const Eigen::Index n = lo_.size();
  if (target.size() != n || q.size() != n || qd.size() != n || kp.size() != n || kd.size() != n ||
      !all_finite(q) || !all_finite(qd))
    return finish(kSafetyStateInvalid);
  if (limits_.tau_max.size() != n) return finish(0);
  uint32_t flags = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(kp[i] > 0.0) || !std::isfinite(kp[i]) || !std::isfinite(kd[i])) continue;
    // |kp (t − q) − kd q̇| ≤ τ_max  ⇔  t ∈ q + (kd q̇ ± τ_max)/kp
    const double lo = q[i] + (kd[i] * qd[i] - limits_.tau_max[i]) / kp[i];
    const double hi = q[i] + (kd[i] * qd[i] + limits_.tau_max[i]) / kp[i];
    double t = target[i];
    if (!std::isfinite(t)) {
      t = last_target_[i];
      flags |= kSafetyTargetNonFinite;
      ++counters_.target_nonfinite;
    }
    if (t < lo || t > hi) {
      t = std::min(std::max(t, lo), hi);
      flags |= kSafetyTorqueClamp;
      ++counters_.torque_clamps;
    }
    // The position limits win over the torque window (q itself may be outside the limits).
    if (t < lo_[i] || t > hi_[i]) {
      t = std::min(std::max(t, lo_[i]), hi_[i]);
      flags |= kSafetyPositionClamp;
      ++counters_.position_clamps;
    }
    target[i] = t;
    last_target_[i] = t;  // what is commanded is the reference of the next rate clamp
  }
  return finish(flags);
}

uint32_t SafetyMonitor::clamp_torque(Eigen::Ref<Eigen::VectorXd> tau) noexcept {
  const Eigen::Index n = lo_.size();
  if (tau.size() != n) return finish(kSafetyStateInvalid);
  uint32_t flags = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    double t = tau[i];
    if (!std::isfinite(t)) {
      t = 0.0;
      flags |= kSafetyTargetNonFinite;
      ++counters_.target_nonfinite;
    }
    if (limits_.tau_max.size() == n && (t > limits_.tau_max[i] || t < -limits_.tau_max[i])) {
      t = t > 0.0 ? limits_.tau_max[i] : -limits_.tau_max[i];
      flags |= kSafetyTorqueClamp;
      ++counters_.torque_clamps;
    }
    tau[i] = t;
  }
  return finish(flags);
}

}  // namespace hdc
