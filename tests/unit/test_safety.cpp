// Safety layer: limit validation, position/rate/torque clamps, tilt, watchdog, the latched
// emergency stop, flag formatting, no allocation per tick.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>

#include "../alloc_counter.h"
#include "hdc/error.h"
#include "hdc/safety.h"

namespace {

using Eigen::Vector3d;
using Eigen::VectorXd;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Three joints with different limits, so per-joint indexing mistakes show.
hdc::SafetyLimits three_joint_limits() {
  hdc::SafetyLimits l;
  l.q_min = (VectorXd(3) << -1.0, -0.5, 0.0).finished();
  l.q_max = (VectorXd(3) << 1.0, 0.5, 2.0).finished();
  l.rate_max = (VectorXd(3) << 2.0, 1.0, 4.0).finished();
  l.tau_max = (VectorXd(3) << 100.0, 40.0, 18.0).finished();
  l.tilt_max = 0.5;
  l.stale_timeout = 0.05;
  return l;
}

hdc::SafetyMonitor armed_monitor(const VectorXd& q0 = VectorXd::Constant(3, 0.25)) {
  hdc::SafetyMonitor m(three_joint_limits());
  REQUIRE(m.arm(q0));
  return m;
}

std::string flags_str(uint32_t f) {
  char buf[256];
  hdc::safety_flags_str(f, buf, sizeof buf);
  return buf;
}

void require_invalid(const hdc::SafetyLimits& l, const std::string& fragment) {
  try {
    hdc::SafetyMonitor m(l);
    FAIL("accepted limits that should fail with '" << fragment << "'");
  } catch (const hdc::Error& e) {
    CHECK(e.status() == hdc::Status::InvalidArgument);
    CHECK_THAT(e.what(), Catch::Contains(fragment));
  }
}

}  // namespace

TEST_CASE("safety limits are validated and the error names the field", "[safety]") {
  hdc::SafetyLimits l = three_joint_limits();
  l.q_max.resize(2);
  require_invalid(l, "q_max has 2 entries");
  l = three_joint_limits();
  l.rate_max[1] = 0.0;
  require_invalid(l, "rate_max[1]");
  l = three_joint_limits();
  l.tau_max[2] = kNaN;
  require_invalid(l, "tau_max[2]");
  l = three_joint_limits();
  l.q_min[0] = 1.5;
  require_invalid(l, "joint 0");
  l = three_joint_limits();
  l.q_margin = 0.3;  // joint 1 spans only 1.0 < 2·0.3 + ... fine; joint 1 needs margin <= 0.5
  CHECK_NOTHROW(hdc::SafetyMonitor(l));
  l.q_margin = 0.6;
  require_invalid(l, "joint 1");
  l = three_joint_limits();
  l.tilt_max = 0.0;
  require_invalid(l, "tilt_max");
  l = three_joint_limits();
  l.stale_timeout = -1.0;
  require_invalid(l, "stale_timeout");
  l = hdc::SafetyLimits{};
  require_invalid(l, "q_min is empty");
  // Rate and torque limits are optional.
  l = three_joint_limits();
  l.rate_max.resize(0);
  l.tau_max.resize(0);
  CHECK_NOTHROW(hdc::SafetyMonitor(l));
}

TEST_CASE("a new monitor is latched until armed, and arm() seeds the rate clamp", "[safety]") {
  hdc::SafetyMonitor m(three_joint_limits());
  CHECK(m.latched());
  CHECK(m.cause() == hdc::kSafetyNotArmed);
  VectorXd t = VectorXd::Zero(3);
  CHECK((m.filter_targets(t, 0.02) & hdc::kSafetyEstopLatched) != 0);

  CHECK_FALSE(m.arm(VectorXd::Zero(2)));                               // wrong size
  CHECK_FALSE(m.arm((VectorXd(3) << 0.0, kNaN, 0.0).finished()));     // non-finite
  CHECK(m.latched());
  // A measured pose outside the limits seeds the clamp with the nearest legal pose.
  REQUIRE(m.arm((VectorXd(3) << 3.0, 0.1, -1.0).finished()));
  CHECK_FALSE(m.latched());
  CHECK(m.cause() == 0);
  CHECK(m.last_target().isApprox((VectorXd(3) << 1.0, 0.1, 0.0).finished()));
}

TEST_CASE("position clamp keeps targets inside the limits (with margin)", "[safety]") {
  hdc::SafetyMonitor m = armed_monitor();
  VectorXd t = (VectorXd(3) << 0.5, 0.2, 1.0).finished();
  CHECK(m.filter_targets(t, 0.0) == hdc::kSafetyOk);  // dt 0: no rate clamp
  CHECK(t.isApprox((VectorXd(3) << 0.5, 0.2, 1.0).finished()));

  t << 5.0, -0.7, -3.0;
  CHECK(m.filter_targets(t, 0.0) == hdc::kSafetyPositionClamp);
  CHECK(t.isApprox((VectorXd(3) << 1.0, -0.5, 0.0).finished()));
  CHECK(m.counters().position_clamps == 3);

  hdc::SafetyLimits l = three_joint_limits();
  l.q_margin = 0.1;
  hdc::SafetyMonitor mm(l);
  REQUIRE(mm.arm(VectorXd::Constant(3, 0.2)));
  t << 5.0, -0.7, 1.95;
  CHECK(mm.filter_targets(t, 0.0) == hdc::kSafetyPositionClamp);
  CHECK(t.isApprox((VectorXd(3) << 0.9, -0.4, 1.9).finished()));
}

TEST_CASE("rate clamp limits each target step to rate_max·dt", "[safety]") {
  hdc::SafetyMonitor m = armed_monitor(VectorXd::Zero(3));
  const double dt = 0.02;
  const VectorXd goal = (VectorXd(3) << 0.9, -0.45, 1.5).finished();
  const VectorXd step = m.limits().rate_max * dt;  // 0.04, 0.02, 0.08 per tick
  VectorXd prev = m.last_target();
  int ticks = 0;
  for (; ticks < 200; ++ticks) {
    VectorXd t = goal;
    const uint32_t f = m.filter_targets(t, dt);
    REQUIRE((f & ~hdc::kSafetyRateClamp) == 0);
    for (int i = 0; i < 3; ++i) REQUIRE(std::abs(t[i] - prev[i]) <= step[i] + 1e-12);
    prev = t;
    if (f == hdc::kSafetyOk) break;
  }
  CHECK(prev.isApprox(goal));
  // The slowest joints decide: joints 0 and 1 need 22.5 steps (0.9/0.04, 0.45/0.02), joint 2
  // 18.75 (1.5/0.08); so 22 calls clamp and the 23rd (index 22) is the first without a clamp.
  CHECK(ticks == 22);
  // A step back within the rate limit passes untouched.
  VectorXd t = goal - 0.5 * step;
  CHECK(m.filter_targets(t, dt) == hdc::kSafetyOk);
  CHECK(t.isApprox(goal - 0.5 * step));
}

TEST_CASE("a non-finite target holds that joint's last safe target", "[safety]") {
  hdc::SafetyMonitor m = armed_monitor((VectorXd(3) << 0.1, 0.2, 0.3).finished());
  VectorXd t = (VectorXd(3) << kNaN, 0.21, -kInf).finished();
  const uint32_t f = m.filter_targets(t, 0.02);
  CHECK(f == hdc::kSafetyTargetNonFinite);
  CHECK(t.isApprox((VectorXd(3) << 0.1, 0.21, 0.3).finished()));
  CHECK(t.allFinite());
  CHECK(m.counters().target_nonfinite == 2);
  CHECK_FALSE(m.latched());  // a bad target is a clamp, not a fault

  VectorXd wrong(2);
  CHECK((m.filter_targets(wrong, 0.02) & hdc::kSafetyStateInvalid) != 0);
  CHECK(m.latched());
}

TEST_CASE("torque clamp: torques and PD targets stay within ±tau_max", "[safety]") {
  hdc::SafetyMonitor m = armed_monitor();
  VectorXd tau = (VectorXd(3) << 150.0, -39.0, kNaN).finished();
  CHECK(m.clamp_torque(tau) == (hdc::kSafetyTorqueClamp | hdc::kSafetyTargetNonFinite));
  CHECK(tau.isApprox((VectorXd(3) << 100.0, -39.0, 0.0).finished()));
  tau << -1000.0, 40.0, -18.0;
  CHECK(m.clamp_torque(tau) == hdc::kSafetyTorqueClamp);
  CHECK(tau.isApprox((VectorXd(3) << -100.0, 40.0, -18.0).finished()));

  const VectorXd q = (VectorXd(3) << 0.0, 0.0, 1.0).finished();
  const VectorXd qd = (VectorXd(3) << 1.0, -2.0, 0.5).finished();
  const VectorXd kp = (VectorXd(3) << 200.0, 100.0, 50.0).finished();
  const VectorXd kd = (VectorXd(3) << 5.0, 2.0, 2.0).finished();
  VectorXd target = (VectorXd(3) << 0.9, -0.5, 1.9).finished();
  const uint32_t f = m.clamp_pd_target(target, q, qd, kp, kd);
  CHECK((f & hdc::kSafetyTorqueClamp) != 0);
  const VectorXd pred = kp.cwiseProduct(target - q) - kd.cwiseProduct(qd);
  for (int i = 0; i < 3; ++i) CHECK(std::abs(pred[i]) <= m.limits().tau_max[i] + 1e-9);
  // Joint 2: τ = 50 (t − 1) − 1 ≤ 18 → t ≤ 1.38 exactly on the bound.
  CHECK(target[2] == Approx(1.38));
  // Joint 1: kp (t) + 4 ≥ −40 → t ≥ −0.44.
  CHECK(target[1] == Approx(-0.44));
  CHECK(m.last_target().isApprox(target));

  // kp 0 (damping) joints are not touched; targets inside the window are not touched.
  VectorXd t2 = (VectorXd(3) << 0.9, 0.1, 1.1).finished();
  const VectorXd kp0 = (VectorXd(3) << 0.0, 100.0, 50.0).finished();
  CHECK(m.clamp_pd_target(t2, q, qd, kp0, kd) == hdc::kSafetyOk);
  CHECK(t2.isApprox((VectorXd(3) << 0.9, 0.1, 1.1).finished()));
}

TEST_CASE("tilt fault when gravity in the IMU frame leaves the cone of tilt_max", "[safety]") {
  const VectorXd q = VectorXd::Constant(3, 0.25), qd = VectorXd::Zero(3);
  for (double axis_sign : {1.0, -1.0}) {
    for (const Vector3d& axis : {Vector3d(1, 0, 0), Vector3d(0, 1, 0), Vector3d(Vector3d(1, 1, 0).normalized())}) {
      hdc::SafetyMonitor m = armed_monitor();
      const double ok_angle = 0.49, bad_angle = 0.51;  // tilt_max 0.5
      Eigen::Quaterniond up(Eigen::AngleAxisd(axis_sign * ok_angle, axis));
      Vector3d g = hdc::gravity_in_body(up);
      CHECK(g.norm() == Approx(1.0));
      CHECK(m.check_state({q, qd, g, 1.0}, 1.0) == hdc::kSafetyOk);
      // Yaw does not tilt.
      g = hdc::gravity_in_body(Eigen::Quaterniond(Eigen::AngleAxisd(2.5, Vector3d::UnitZ())) * up);
      CHECK(m.check_state({q, qd, g, 1.01}, 1.01) == hdc::kSafetyOk);
      g = hdc::gravity_in_body(Eigen::Quaterniond(Eigen::AngleAxisd(axis_sign * bad_angle, axis)));
      CHECK(m.check_state({q, qd, g, 1.02}, 1.02) == (hdc::kSafetyTilt | hdc::kSafetyEstopLatched));
      CHECK(m.cause() == hdc::kSafetyTilt);
    }
  }
  // Upside down is the largest tilt, and a gravity vector of absurd length is invalid data.
  hdc::SafetyMonitor m = armed_monitor();
  CHECK((m.check_state({q, qd, Vector3d(0, 0, 1), 0.0}, 0.0) & hdc::kSafetyTilt) != 0);
  hdc::SafetyMonitor m2 = armed_monitor();
  CHECK((m2.check_state({q, qd, Vector3d(0, 0, -9.81), 0.0}, 0.0) & hdc::kSafetyStateInvalid) != 0);
  hdc::SafetyMonitor m3 = armed_monitor();
  CHECK((m3.check_state({q, qd, Vector3d(0, 0, 0), 0.0}, 0.0) & hdc::kSafetyStateInvalid) != 0);
}

TEST_CASE("non-finite or wrongly sized measured state is a fault", "[safety]") {
  const Vector3d g(0, 0, -1);
  const VectorXd ok = VectorXd::Zero(3);
  VectorXd bad = ok;
  bad[1] = kNaN;
  hdc::SafetyMonitor a = armed_monitor();
  CHECK(a.check_state({bad, ok, g, 0.0}, 0.0) == (hdc::kSafetyStateInvalid | hdc::kSafetyEstopLatched));
  hdc::SafetyMonitor b = armed_monitor();
  CHECK((b.check_state({ok, bad, g, 0.0}, 0.0) & hdc::kSafetyStateInvalid) != 0);
  hdc::SafetyMonitor c = armed_monitor();
  CHECK((c.check_state({ok, ok, Vector3d(0, kInf, -1), 0.0}, 0.0) & hdc::kSafetyStateInvalid) != 0);
  hdc::SafetyMonitor d = armed_monitor();
  CHECK((d.check_state({VectorXd::Zero(4), ok, g, 0.0}, 0.0) & hdc::kSafetyStateInvalid) != 0);
}

TEST_CASE("watchdog: stale, future or backwards time stamps are a fault", "[safety]") {
  const VectorXd q = VectorXd::Constant(3, 0.25), qd = VectorXd::Zero(3);
  const Vector3d g(0, 0, -1);
  hdc::SafetyMonitor m = armed_monitor();
  // Input 40 ms old with a 50 ms timeout: fine; the same input 60 ms later: stale.
  CHECK(m.check_state({q, qd, g, 10.0}, 10.04) == hdc::kSafetyOk);
  CHECK(m.check_state({q, qd, g, 10.0}, 10.06) == (hdc::kSafetyStale | hdc::kSafetyEstopLatched));

  hdc::SafetyMonitor back = armed_monitor();
  CHECK(back.check_state({q, qd, g, 10.0}, 10.0) == hdc::kSafetyOk);
  CHECK((back.check_state({q, qd, g, 9.99}, 10.01) & hdc::kSafetyStale) != 0);  // went back

  hdc::SafetyMonitor future = armed_monitor();
  CHECK((future.check_state({q, qd, g, 11.0}, 10.0) & hdc::kSafetyStale) != 0);
  hdc::SafetyMonitor nan_time = armed_monitor();
  CHECK((nan_time.check_state({q, qd, g, kNaN}, 10.0) & hdc::kSafetyStale) != 0);
}

TEST_CASE("the emergency stop latches until a deliberate arm()", "[safety]") {
  const VectorXd q = VectorXd::Constant(3, 0.25), qd = VectorXd::Zero(3);
  const Vector3d up(0, 0, -1), tilted(0, std::sin(1.0), -std::cos(1.0));
  hdc::SafetyMonitor m = armed_monitor();
  CHECK(m.check_state({q, qd, up, 0.00}, 0.00) == hdc::kSafetyOk);
  CHECK((m.check_state({q, qd, tilted, 0.02}, 0.02) & hdc::kSafetyTilt) != 0);
  // The fault is gone but the latch stays, on every call.
  for (int i = 0; i < 10; ++i) {
    const double t = 0.04 + 0.02 * i;
    CHECK(m.check_state({q, qd, up, t}, t) == hdc::kSafetyEstopLatched);
    VectorXd target = q;
    CHECK(m.filter_targets(target, 0.02) == hdc::kSafetyEstopLatched);
  }
  CHECK(m.latched());
  CHECK(m.cause() == hdc::kSafetyTilt);
  // A second, different fault adds to the cause.
  CHECK((m.check_state({q, qd, up, 0.0}, 1.0) & hdc::kSafetyStale) != 0);
  CHECK(m.cause() == (hdc::kSafetyTilt | hdc::kSafetyStale));
  CHECK(m.counters().faults == 2);

  REQUIRE(m.arm(q));
  CHECK_FALSE(m.latched());
  CHECK(m.check_state({q, qd, up, 2.0}, 2.0) == hdc::kSafetyOk);
  // A persisting fault latches again right after arming.
  CHECK((m.check_state({q, qd, tilted, 2.02}, 2.02) & hdc::kSafetyEstopLatched) != 0);
  REQUIRE(m.arm(q));
  m.request_estop();
  CHECK(m.latched());
  CHECK(m.cause() == hdc::kSafetyEstopRequest);
  CHECK(m.check_state({q, qd, up, 2.04}, 2.04) == hdc::kSafetyEstopLatched);
}

TEST_CASE("safety flags format for logs without allocating", "[safety]") {
  CHECK(flags_str(0) == "ok");
  CHECK(flags_str(hdc::kSafetyRateClamp) == "rate_clamp");
  CHECK(flags_str(hdc::kSafetyPositionClamp | hdc::kSafetyTilt | hdc::kSafetyEstopLatched) ==
        "position_clamp|tilt|estop_latched");
  CHECK(flags_str(1u << 30) == "unknown");
  CHECK(std::string(hdc::safety_flag_name(hdc::kSafetyStale)) == "stale");
  char small[8];
  const size_t need = hdc::safety_flags_str(hdc::kSafetyPositionClamp | hdc::kSafetyRateClamp, small, sizeof small);
  CHECK(need == std::string("position_clamp|rate_clamp").size());
  CHECK(std::string(small) == "positio");
  hdc_test::AllocationScope scope;
  char buf[128];
  hdc::safety_flags_str(0xffffffffu, buf, sizeof buf);
  CHECK(scope.count() == 0);
}

TEST_CASE("safety checks do not allocate per tick", "[safety]") {
  hdc::SafetyMonitor m = armed_monitor();
  const VectorXd q = VectorXd::Constant(3, 0.25), qd = VectorXd::Zero(3);
  const VectorXd kp = VectorXd::Constant(3, 100.0), kd = VectorXd::Constant(3, 2.0);
  const Vector3d g(0, 0, -1);
  VectorXd target(3), tau(3);
  uint32_t all = 0;
  hdc_test::AllocationScope scope;
  for (int i = 0; i < 1000; ++i) {
    const double t = 0.002 * i;
    all |= m.check_state({q, qd, g, t}, t);
    target << std::sin(t) * 3, kNaN, 1.0;
    all |= m.filter_targets(target, 0.002);
    all |= m.clamp_pd_target(target, q, qd, kp, kd);
    tau << 500.0 * std::sin(t), 0.0, -50.0;
    all |= m.clamp_torque(tau);
  }
  CHECK(scope.count() == 0);
  CHECK((all & hdc::kSafetyFaultMask) == 0);
  CHECK((all & hdc::kSafetyRateClamp) != 0);
}
