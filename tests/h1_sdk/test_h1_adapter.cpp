// H1 adapter against a fake robot with a fake clock: index map, decoding, the deployment
// phases, every safety path into damping, the deliberate reset, pelvis estimation, no
// allocation per tick.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "../alloc_counter.h"
#include "h1_adapter.h"
#include "hdc/error.h"
#include "transport.h"

namespace {

using hdc::h1::Phase;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using Eigen::VectorXd;

const std::shared_ptr<const hdc::RobotModel>& h1_model() {
  static const auto model = hdc::RobotModel::load(std::string(HDC_SOURCE_DIR) + "/robots/h1/h1.json");
  return model;
}

// Facts §2.1: SDK motor index of each URDF joint.
constexpr int kFactsMotor[19] = {7, 3, 4, 5, 10, 8, 0, 1, 2, 11, 6, 16, 17, 18, 19, 12, 13, 14, 15};

// Ticks the adapter at 50 Hz on a fake clock, the fake robot integrating in between.
struct Rig {
  explicit Rig(hdc::Policy& policy, hdc::h1::AdapterConfig cfg = fast_config())
      : adapter(h1_model(), policy, cfg), dt(cfg.dt) {
    robot.advance(0.0, now);  // first state
  }
  static hdc::h1::AdapterConfig fast_config() {
    hdc::h1::AdapterConfig c;
    c.zero_torque_s = 0.2;
    c.blend_s = 1.0;
    return c;
  }
  hdc::h1::TickReport step() {
    hdc::h1::TickReport r;
    REQUIRE(hdc::h1::step_once(robot, adapter, now, state_buf, cmd_buf, r));
    now += dt;
    robot.advance(dt, now);
    return r;
  }
  // Steps until the phase is p (at most max ticks); returns the number of ticks.
  int run_until(Phase p, int max = 1000) {
    for (int i = 0; i < max; ++i)
      if (step().phase == p) return i + 1;
    FAIL("phase " << hdc::h1::phase_name(p) << " not reached in " << max << " ticks");
    return -1;
  }
  const hdc::h1::MotorCmd& motor_cmd(int joint) const {
    return robot.last_cmd.motor_cmd[adapter.motor_of_joint(joint)];
  }

  hdc::h1::FakeRobot robot;
  hdc::h1::H1Adapter adapter;
  double dt;
  double now = 100.0;
  hdc::h1::LowState state_buf{};
  hdc::h1::LowCmd cmd_buf{};
};

// A policy whose output the test controls.
struct ScriptedPolicy final : hdc::Policy {
  VectorXd out = VectorXd::Zero(19);
  hdc::Status status = hdc::Status::Ok, reset_status = hdc::Status::Ok;
  int resets = 0, steps = 0;
  std::string name() const override { return "scripted"; }
  hdc::Status reset(const hdc::RobotState&) override {
    ++resets;
    return reset_status;
  }
  hdc::Status act(const hdc::RobotState&, double, Eigen::Ref<VectorXd> target) override {
    ++steps;
    target = out;
    return status;
  }
};

void require_damping_cmd(const Rig& rig) {
  for (int j = 0; j < 19; ++j) {
    INFO("joint " << j);
    REQUIRE(rig.motor_cmd(j).kp == 0.0f);
    REQUIRE(rig.motor_cmd(j).kd == 8.0f);
    REQUIRE(rig.motor_cmd(j).dq == 0.0f);
    REQUIRE(rig.motor_cmd(j).tau == 0.0f);
  }
}

}  // namespace

TEST_CASE("the motor map comes from the robot spec and matches the facts", "[h1_sdk][adapter]") {
  hdc::h1::HoldPosePolicy policy;
  hdc::h1::H1Adapter a(h1_model(), policy);
  bool used[hdc::h1::kNumMotors] = {};
  for (int j = 0; j < 19; ++j) {
    CHECK(a.motor_of_joint(j) == kFactsMotor[j]);
    used[a.motor_of_joint(j)] = true;
  }
  for (int m = 0; m < hdc::h1::kNumMotors; ++m) CHECK(used[m] == (m != 9));  // motor 9 is unused
}

TEST_CASE("weak and strong motor modes, the unused motor stays at zero torque", "[h1_sdk][adapter]") {
  hdc::h1::HoldPosePolicy policy;
  Rig rig(policy);
  rig.run_until(Phase::Control);
  rig.step();
  const hdc::h1::LowCmd& c = rig.robot.last_cmd;
  for (int m = 0; m < hdc::h1::kNumMotors; ++m) {
    INFO("motor " << m);
    // Ankles (10, 11) and arms (12..19) are weak motors (mode 0x01), the rest strong (0x0A).
    CHECK(c.motor_cmd[m].mode == (m >= 10 ? hdc::h1::kModeWeak : hdc::h1::kModeStrong));
  }
  CHECK(c.motor_cmd[9].kp == 0.0f);
  CHECK(c.motor_cmd[9].kd == 0.0f);
  CHECK(c.motor_cmd[9].q == hdc::h1::kPosStop);
  CHECK(c.motor_cmd[9].dq == hdc::h1::kVelStop);
  // Control uses the spec's gains per joint.
  const VectorXd kp = h1_model()->spec().kp(), kd = h1_model()->spec().kd();
  for (int j = 0; j < 19; ++j) {
    CHECK(rig.motor_cmd(j).kp == static_cast<float>(kp[j]));
    CHECK(rig.motor_cmd(j).kd == static_cast<float>(kd[j]));
  }
  CHECK(rig.robot.bad_crc == 0);
}

TEST_CASE("LowState decodes into URDF order with the IMU quaternion as w,x,y,z", "[h1_sdk][adapter]") {
  hdc::h1::HoldPosePolicy policy;
  hdc::h1::H1Adapter a(h1_model(), policy);
  hdc::h1::LowState s{};
  for (int m = 0; m < hdc::h1::kNumMotors; ++m) {
    s.motor_state[m].q = 0.01f * m;
    s.motor_state[m].dq = -0.1f * m;
  }
  const Quaterniond q(Eigen::AngleAxisd(0.3, Vector3d(1, 2, 3).normalized()));
  s.imu_state.quaternion[0] = static_cast<float>(q.w());
  s.imu_state.quaternion[1] = static_cast<float>(q.x());
  s.imu_state.quaternion[2] = static_cast<float>(q.y());
  s.imu_state.quaternion[3] = static_cast<float>(q.z());
  s.imu_state.gyroscope[0] = 0.5f;
  s.imu_state.gyroscope[2] = -0.25f;
  hdc::RobotState st(19);
  a.decode(s, st);
  for (int j = 0; j < 19; ++j) {
    CHECK(st.q[j] == Approx(0.01 * kFactsMotor[j]).margin(1e-6));
    CHECK(st.qd[j] == Approx(-0.1 * kFactsMotor[j]).margin(1e-6));
  }
  CHECK(st.imu_quat.angularDistance(q) < 1e-6);
  CHECK(st.imu_gyro.isApprox(Vector3d(0.5, 0.0, -0.25)));
}

TEST_CASE("pelvis pose from a head position, the IMU orientation and the waist angle", "[h1_sdk][adapter]") {
  hdc::h1::HoldPosePolicy policy;
  hdc::h1::H1Adapter a(h1_model(), policy);
  const double waist = 0.4;
  const Quaterniond torso(Eigen::AngleAxisd(0.7, Vector3d::UnitZ()) * Eigen::AngleAxisd(0.1, Vector3d::UnitY()));
  const Vector3d head(1.0, -2.0, 1.7);
  a.set_head_position(head);
  hdc::h1::LowState s{};
  s.motor_state[6].q = static_cast<float>(waist);  // torso joint = SDK motor 6
  s.imu_state.quaternion[0] = static_cast<float>(torso.w());
  s.imu_state.quaternion[1] = static_cast<float>(torso.x());
  s.imu_state.quaternion[2] = static_cast<float>(torso.y());
  s.imu_state.quaternion[3] = static_cast<float>(torso.z());
  hdc::RobotState st(19);
  a.decode(s, st);
  // Torso = pelvis · Rz(waist) (the torso joint is a z rotation at the pelvis origin); the head
  // is 0.75 m along the pelvis z axis.
  const Quaterniond pelvis = torso * Quaterniond(Eigen::AngleAxisd(-waist, Vector3d::UnitZ()));
  CHECK(st.root_quat.angularDistance(pelvis) < 1e-5);
  CHECK((st.root_pos - (head - pelvis * Vector3d(0, 0, 0.75))).norm() < 1e-5);
}

TEST_CASE("phases: zero torque, blend to home, control", "[h1_sdk][adapter]") {
  hdc::h1::HoldPosePolicy policy;
  Rig rig(policy);
  CHECK(rig.adapter.phase() == Phase::ZeroTorque);
  // Zero torque: no gains, stop values, for zero_torque_s (0.2 s = 10 ticks at 50 Hz).
  int zt = 0;
  while (rig.step().phase == Phase::ZeroTorque) {
    ++zt;
    for (int j = 0; j < 19; ++j) {
      REQUIRE(rig.motor_cmd(j).kp == 0.0f);
      REQUIRE(rig.motor_cmd(j).kd == 0.0f);
      REQUIRE(rig.motor_cmd(j).q == hdc::h1::kPosStop);
    }
  }
  CHECK(zt == 10);
  // Blend: targets go smoothly from the measured pose (all zero) to home over blend_s.
  const VectorXd home = h1_model()->spec().home_q();
  double prev_err = (rig.adapter.target() - home).norm();
  int blend = 1;
  while (rig.step().phase == Phase::Blend) {
    ++blend;
    const double err = (rig.adapter.target() - home).norm();
    REQUIRE(err <= prev_err + 1e-12);
    prev_err = err;
  }
  CHECK(blend == 50);  // 1 s at 50 Hz (the last blend tick hands over to control)
  CHECK(rig.adapter.phase() == Phase::Control);
  CHECK((rig.adapter.target() - home).norm() < 1e-9);
  // Control: the hold policy keeps the robot near home.
  for (int i = 0; i < 100; ++i) REQUIRE(rig.step().policy_ran);
  VectorXd q(19);
  for (int j = 0; j < 19; ++j) q[j] = rig.robot.q[rig.adapter.motor_of_joint(j)];
  CHECK((q - home).cwiseAbs().maxCoeff() < 0.05);
  CHECK(rig.robot.bad_crc == 0);
  CHECK(rig.adapter.safety().counters().faults == 0);
}

TEST_CASE("without auto start the blend waits for request_start()", "[h1_sdk][adapter]") {
  hdc::h1::HoldPosePolicy policy;
  hdc::h1::AdapterConfig c = Rig::fast_config();
  c.auto_start = false;
  Rig rig(policy, c);
  for (int i = 0; i < 100; ++i) REQUIRE(rig.step().phase == Phase::ZeroTorque);
  rig.adapter.request_start();
  CHECK(rig.step().phase == Phase::Blend);
}

TEST_CASE("a tilt fault in control goes to damping and stays until a deliberate reset", "[h1_sdk][adapter]") {
  hdc::h1::HoldPosePolicy policy;
  Rig rig(policy);
  rig.run_until(Phase::Control);
  rig.robot.imu_quat = Quaterniond(Eigen::AngleAxisd(1.0, Vector3d::UnitX()));  // > tilt_max 0.8
  rig.step();  // the fake publishes the tilted state after this tick
  const hdc::h1::TickReport r = rig.step();
  CHECK(r.phase == Phase::Damping);
  CHECK((r.safety & hdc::kSafetyTilt) != 0);
  require_damping_cmd(rig);
  // Upright again: still damping, for as long as nobody resets.
  rig.robot.imu_quat = Quaterniond::Identity();
  for (int i = 0; i < 50; ++i) REQUIRE(rig.step().phase == Phase::Damping);
  require_damping_cmd(rig);
  CHECK(rig.adapter.safety().cause() == hdc::kSafetyTilt);
  // Reset → zero torque first, then the blend after zero_torque_s again.
  CHECK(rig.adapter.reset());
  CHECK(rig.step().phase == Phase::ZeroTorque);
  CHECK(rig.run_until(Phase::Blend) == 10);
  CHECK_FALSE(rig.adapter.reset());  // only from damping
  rig.run_until(Phase::Control);
}

TEST_CASE("stale state (the robot stops publishing) trips the watchdog", "[h1_sdk][adapter]") {
  hdc::h1::HoldPosePolicy policy;
  Rig rig(policy);  // stale_timeout 0.05 s, ticks 0.02 s
  rig.run_until(Phase::Control);
  rig.robot.frozen = true;
  int ticks = 0;
  hdc::h1::TickReport r;
  do {
    r = rig.step();
    ++ticks;
  } while (r.phase == Phase::Control && ticks < 10);
  CHECK(r.phase == Phase::Damping);
  CHECK((r.safety & hdc::kSafetyStale) != 0);
  CHECK(ticks == 4);  // state ages 0, 0.02, 0.04 s pass; 0.06 > 0.05 trips
  require_damping_cmd(rig);
}

TEST_CASE("non-finite measured joints go to damping", "[h1_sdk][adapter]") {
  hdc::h1::HoldPosePolicy policy;
  Rig rig(policy);
  rig.run_until(Phase::Blend);
  rig.robot.q[4] = std::numeric_limits<float>::quiet_NaN();
  rig.robot.advance(0.0, rig.now);
  const hdc::h1::TickReport r = rig.step();
  CHECK(r.phase == Phase::Damping);
  CHECK((r.safety & hdc::kSafetyStateInvalid) != 0);
}

TEST_CASE("policy output is clamped, NaN is held, a failing policy means damping", "[h1_sdk][adapter]") {
  ScriptedPolicy policy;
  Rig rig(policy);
  rig.run_until(Phase::Control);
  const VectorXd home = h1_model()->spec().home_q();
  CHECK(policy.resets == 1);
  // Far outside the joint limits: position clamp (and the rate clamp on the way).
  policy.out = VectorXd::Constant(19, 10.0);
  hdc::h1::TickReport r = rig.step();
  CHECK(r.phase == Phase::Control);
  CHECK((r.safety & (hdc::kSafetyRateClamp | hdc::kSafetyPositionClamp | hdc::kSafetyTorqueClamp)) != 0);
  const auto& spec = h1_model()->spec();
  for (int i = 0; i < 200; ++i) rig.step();
  for (int j = 0; j < 19; ++j) {
    INFO("joint " << j);
    CHECK(rig.motor_cmd(j).q <= spec.joints[j].upper - 0.02 + 1e-6);
    CHECK(std::isfinite(rig.motor_cmd(j).q));
  }
  // NaN targets: the last safe target is held, no fault.
  policy.out = home;
  for (int i = 0; i < 300; ++i) rig.step();
  policy.out = VectorXd::Constant(19, std::numeric_limits<double>::quiet_NaN());
  r = rig.step();
  CHECK(r.phase == Phase::Control);
  CHECK((r.safety & hdc::kSafetyTargetNonFinite) != 0);
  for (int j = 0; j < 19; ++j) CHECK(std::isfinite(rig.motor_cmd(j).q));
  // The policy reports failure: damping.
  policy.status = hdc::Status::NonFinite;
  r = rig.step();
  CHECK(r.phase == Phase::Damping);
  require_damping_cmd(rig);
  CHECK(rig.robot.bad_crc == 0);
}

TEST_CASE("operator e-stop from any phase, and a failing policy reset means damping", "[h1_sdk][adapter]") {
  for (Phase at : {Phase::ZeroTorque, Phase::Blend, Phase::Control}) {
    INFO("phase " << hdc::h1::phase_name(at));
    hdc::h1::HoldPosePolicy policy;
    Rig rig(policy);
    if (at != Phase::ZeroTorque) rig.run_until(at);
    rig.adapter.request_estop();
    CHECK(rig.step().phase == Phase::Damping);
    require_damping_cmd(rig);
  }
  ScriptedPolicy bad;
  bad.reset_status = hdc::Status::State;
  Rig rig(bad);
  rig.run_until(Phase::Damping, 200);
  CHECK(bad.resets == 1);
  CHECK(bad.steps == 0);
}

TEST_CASE("the hold-pose policy is an hdc::Policy: Ok, or Shape for the wrong target size", "[h1_sdk][adapter]") {
  hdc::h1::HoldPosePolicy hold;
  hdc::Policy& policy = hold;
  CHECK(policy.name() == "hold_pose");
  hdc::RobotState state(19);
  state.q.setConstant(0.25);
  REQUIRE(policy.reset(state) == hdc::Status::Ok);
  VectorXd target = VectorXd::Zero(19), wrong = VectorXd::Zero(18);
  CHECK(policy.act(state, 0.5, target) == hdc::Status::Ok);
  CHECK(target == state.q);
  CHECK(policy.act(state, 0.5, wrong) == hdc::Status::Shape);
}

TEST_CASE("the adapter rejects a spec without the H1 SDK map", "[h1_sdk][adapter]") {
  hdc::RobotSpec spec = h1_model()->spec();
  spec.sdk_num_motors = 12;
  auto model = std::make_shared<const hdc::RobotModel>(spec);
  hdc::h1::HoldPosePolicy policy;
  CHECK_THROWS_WITH(hdc::h1::H1Adapter(model, policy), Catch::Contains("sdk.num_motors is 12"));
  spec = h1_model()->spec();
  spec.joints[3].sdk_motor = -1;
  model = std::make_shared<const hdc::RobotModel>(spec);
  CHECK_THROWS_WITH(hdc::h1::H1Adapter(model, policy), Catch::Contains("left_knee_joint has no SDK motor"));
  hdc::h1::AdapterConfig c;
  c.blend_s = 0.0;
  CHECK_THROWS_WITH(hdc::h1::H1Adapter(h1_model(), policy, c), Catch::Contains("blend_s"));
}

TEST_CASE("adapter ticks do not allocate", "[h1_sdk][adapter]") {
  hdc::h1::HoldPosePolicy policy;
  Rig rig(policy);
  rig.run_until(Phase::Control);
  hdc_test::AllocationScope scope;
  for (int i = 0; i < 200; ++i) rig.step();
  rig.adapter.request_estop();
  for (int i = 0; i < 10; ++i) rig.step();
  CHECK(scope.count() == 0);
}
