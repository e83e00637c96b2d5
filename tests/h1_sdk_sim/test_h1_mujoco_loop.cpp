// The H1 adapter in a loop against MuJoCo: the simulated robot produces LowState and consumes
// LowCmd (motor-side PD law, CRC checked); the adapter runs zero torque → blend → control →
// damping. The robot hangs in a gantry (a pelvis harness) as on a real bring-up: the H1 does not
// stand on plain PD (docs/robot.md), and a balancing policy is not part of this test.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "../unit/test_model_util.h"
#include "h1_adapter.h"
#include "hdc_policy.h"
#include "hdc/kinematics.h"
#include "mujoco_robot.h"
#include "sim.h"
#include "transport.h"

namespace {

using hdc::h1::Phase;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using Eigen::VectorXd;

struct World {
  World()
      : model(hdc::RobotModel::load(hdc::sim::default_spec_path())),
        scene(std::make_shared<const hdc::sim::SimModel>(hdc::sim::default_scene_path(),
                                                         hdc::sim::RobotConfig::from_spec(model->spec()))),
        robot(scene, model->spec()) {
    const hdc::RobotSpec& s = model->spec();
    robot.reset(s.home_root_pos, s.home_root_quat, s.home_q());
  }
  VectorXd joints() const {
    VectorXd q(19);
    for (int j = 0; j < 19; ++j) q[j] = robot.joint_q(j);
    return q;
  }
  std::shared_ptr<const hdc::RobotModel> model;
  std::shared_ptr<const hdc::sim::SimModel> scene;
  hdc::h1::MujocoRobot robot;
};

struct Loop {
  Loop(World& w, hdc::Policy& p, hdc::h1::AdapterConfig c) : world(w), adapter(w.model, p, c), dt(c.dt) {}
  // Steps while the phase stays p (at most max ticks); returns the report that left it.
  hdc::h1::TickReport step_while(Phase p, int max = 1000) {
    for (int i = 0; i < max; ++i) {
      const hdc::h1::TickReport r = step();
      if (r.phase != p) return r;
    }
    char flags[128];
    hdc::safety_flags_str(adapter.safety().cause(), flags, sizeof flags);
    FAIL("still in " << hdc::h1::phase_name(p) << " after " << max << " ticks; safety cause " << flags);
    return {};
  }
  hdc::h1::TickReport step() {
    adapter.set_head_position(world.robot.head_position());  // "SLAM"
    hdc::h1::TickReport r;
    REQUIRE(hdc::h1::step_once(world.robot, adapter, world.robot.time(), state, cmd, r));
    world.robot.advance(dt);
    return r;
  }
  World& world;
  hdc::h1::H1Adapter adapter;
  double dt;
  hdc::h1::LowState state{};
  hdc::h1::LowCmd cmd{};
};

// A random model over the 3-point observation (plus `obs_extra` trailing inputs) whose actions
// stay near home: act_mean = home, act_std = 0.05. Untrained: it checks plumbing, not tracking.
// A 3-point model for this robot (hdc.config "robot", "control_hz" and "observation" as the
// model↔robot check of hdc/compat.h wants them); `terms` adds optional-term flags to the
// observation section, e.g. "\"latency\": true".
std::shared_ptr<const hdc::Model> near_home_model(const hdc::RobotSpec& spec, int obs_extra, const std::string& terms,
                                                  uint64_t seed) {
  const VectorXd home = spec.home_q();
  hdc::HdcConfig c = hdc_test::small_config();
  c.model.obs_dim = 71 + obs_extra;
  c.model.action_dim = 19;
  c.robot = spec.robot;
  c.control_hz = 1.0 / spec.control_dt;
  const auto list = [](const std::vector<std::string>& names) {
    std::string out = "[";
    for (size_t i = 0; i < names.size(); ++i) out += (i ? ", \"" : "\"") + names[i] + "\"";
    return out + "]";
  };
  std::vector<std::string> joints;
  for (const auto& j : spec.joints) joints.push_back(j.name);
  c.observation_json = "{\"goal\": \"3point\", \"joints\": " + list(joints) + ", \"bodies\": " + list(spec.three_point) +
                       ", \"imu_body\": \"" + spec.imu_body + "\"" + (terms.empty() ? "" : ", " + terms) + "}";
  c.json = hdc::to_json(c);
  auto tensors = hdc_test::random_tensors(c.model, seed);
  for (int j = 0; j < 19; ++j) {
    tensors["norm.act_mean"].data[j] = static_cast<float>(home[j]);
    tensors["norm.act_std"].data[j] = 0.05f;
  }
  return hdc_test::model_from_bytes(hdc_test::model_bytes(c, tensors));
}

// A reference that stands at home for `frames` frames at 30 fps.
hdc::MotionClip standing_clip(const hdc::RobotSpec& spec, int frames) {
  hdc::MotionClip clip;
  clip.fps = 30.0;
  clip.q.resize(19, frames);
  for (int k = 0; k < frames; ++k) {
    clip.root_pos.push_back(spec.home_root_pos);
    clip.root_quat.push_back(spec.home_root_quat);
    clip.q.col(k) = spec.home_q();
  }
  return clip;
}

}  // namespace

TEST_CASE("H1 adapter against MuJoCo: zero torque, blend to home, control, damping on a tilt", "[sim][h1_sdk]") {
  World world;
  hdc::h1::HoldPosePolicy policy;
  hdc::h1::AdapterConfig cfg;
  cfg.zero_torque_s = 0.5;
  cfg.blend_s = 2.0;
  Loop loop(world, policy, cfg);
  const VectorXd home = world.model->spec().home_q();

  // Zero torque: the limp robot sags in the harness, the joints leave the home pose.
  loop.step_while(Phase::ZeroTorque);
  const double sag = (world.joints() - home).cwiseAbs().maxCoeff();
  INFO("largest joint deviation after zero torque: " << sag << " rad");
  CHECK(sag > 0.05);

  // Blend back to home, then control (holding the pose).
  loop.step_while(Phase::Blend);
  REQUIRE(loop.adapter.phase() == Phase::Control);
  double worst = 0.0, worst_root = 0.0, worst_rot = 0.0;
  int worst_joint = -1;
  for (int i = 0; i < 100; ++i) {  // 2 s
    const hdc::h1::TickReport r = loop.step();
    REQUIRE(r.phase == Phase::Control);
    REQUIRE((r.safety & hdc::kSafetyFaultMask) == 0);
    int jmax = 0;
    const double e = (world.joints() - home).cwiseAbs().maxCoeff(&jmax);
    if (e > worst) {
      worst = e;
      worst_joint = jmax;
    }
    // The pelvis estimated from the head position, IMU quaternion and q (one tick old: the
    // state the adapter decoded) matches the simulator's pelvis.
    worst_root = std::max(worst_root, (loop.adapter.state().root_pos - world.robot.root_pos()).norm());
    worst_rot = std::max(worst_rot, loop.adapter.state().root_quat.angularDistance(world.robot.root_quat()));
  }
  INFO("control: joint error " << worst << " rad (joint " << worst_joint << "), pelvis estimate error " << worst_root << " m, " << worst_rot
                               << " rad (includes one tick of motion)");
  // The feet stand on the floor while the harness holds the pelvis: the legs carry part of the
  // weight, and PD deflects under it (measured 0.10 rad at the left knee, kp 300).
  CHECK(worst < 0.15);
  CHECK(worst_root < 0.01);
  CHECK(worst_rot < 0.01);
  CHECK(world.robot.bad_crc == 0);
  CHECK(world.robot.accepted == loop.adapter.phase_ticks()[0] + loop.adapter.phase_ticks()[1] +
                                    loop.adapter.phase_ticks()[2]);

  // Tilt the harness slowly about x: the tilt fault (0.8 rad) trips and the robot is damped.
  double tilt = 0.0;
  hdc::h1::TickReport r;
  for (int i = 0; i < 200 && (r = loop.step()).phase == Phase::Control; ++i) {
    tilt += 0.01;
    world.robot.gantry_quat = Quaterniond(Eigen::AngleAxisd(tilt, Vector3d::UnitX()));
  }
  REQUIRE(r.phase == Phase::Damping);
  CHECK((r.safety & hdc::kSafetyTilt) != 0);
  const double torso_tilt = std::acos(std::clamp(-hdc::gravity_in_body(world.robot.root_quat()).z(), -1.0, 1.0));
  INFO("tilt when damping started: " << torso_tilt << " rad");
  CHECK(torso_tilt > 0.6);
  // Damping: kp 0, kd 8 on every joint; the limp robot's joints move slowly.
  double fastest = 0.0;
  for (int i = 0; i < 50; ++i) {
    REQUIRE(loop.step().phase == Phase::Damping);
    for (int j = 0; j < 19; ++j) {
      const hdc::h1::MotorCmd& c = loop.cmd.motor_cmd[loop.adapter.motor_of_joint(j)];
      REQUIRE(c.kp == 0.0f);
      REQUIRE(c.kd == 8.0f);
      fastest = std::max(fastest, std::abs(world.robot.joint_qd(j)));
    }
  }
  INFO("fastest joint while damped: " << fastest << " rad/s");
  CHECK(fastest < 3.0);
}

TEST_CASE("HDC controller (random model) through the SDK messages against MuJoCo", "[sim][h1_sdk]") {
  World world;
  const hdc::RobotSpec& spec = world.model->spec();
  const VectorXd home = spec.home_q();
  const auto model = near_home_model(spec, 0, "", 3);
  hdc::ControllerParams params;
  params.seed = 1;
  hdc::h1::HdcPolicy policy(model, "<near-home model>", world.model,
                            hdc::ReferenceMotion(standing_clip(spec, 91), world.model, 0.02), params);
  hdc::h1::AdapterConfig cfg;
  cfg.zero_torque_s = 0.2;
  cfg.blend_s = 1.0;
  Loop loop(world, policy, cfg);
  loop.step_while(Phase::ZeroTorque);
  REQUIRE(loop.step_while(Phase::Blend).phase == Phase::Control);
  double worst = 0.0;
  for (int i = 0; i < 100; ++i) {
    const hdc::h1::TickReport r = loop.step();
    REQUIRE(r.phase == Phase::Control);
    REQUIRE(r.policy_ran);
    REQUIRE(policy.last_status() == hdc::Status::Ok);
    REQUIRE((r.safety & hdc::kSafetyFaultMask) == 0);
    for (int j = 0; j < 19; ++j) {
      const float qc = loop.cmd.motor_cmd[loop.adapter.motor_of_joint(j)].q;
      REQUIRE(std::isfinite(qc));
      REQUIRE(qc >= spec.joints[j].lower);
      REQUIRE(qc <= spec.joints[j].upper);
    }
    worst = std::max(worst, (world.joints() - home).cwiseAbs().maxCoeff());
  }
  INFO("largest joint deviation from home under the random model: " << worst << " rad");
  CHECK(worst < 0.5);
  CHECK(world.robot.bad_crc == 0);
}

TEST_CASE("HDC controller with the latency and prev_action terms needs the latency, then runs", "[sim][h1_sdk]") {
  World world;
  const hdc::RobotSpec& spec = world.model->spec();
  const auto model =
      near_home_model(spec, 1 + 19, R"("latency": true, "prev_action": true)", 4);
  REQUIRE(model->config().observation_terms.prev_action);
  const hdc::ReferenceMotion ref(standing_clip(spec, 31), world.model, 0.02);
  CHECK_THROWS_WITH(hdc::h1::HdcPolicy(model, "<terms model>", world.model, ref), Catch::Contains("--latency-ms"));
  hdc::h1::HdcPolicy policy(model, "<terms model>", world.model, ref, {}, 0.04);
  hdc::h1::AdapterConfig cfg;
  cfg.zero_torque_s = 0.2;
  cfg.blend_s = 0.5;
  Loop loop(world, policy, cfg);
  loop.step_while(Phase::ZeroTorque);
  REQUIRE(loop.step_while(Phase::Blend).phase == Phase::Control);
  for (int i = 0; i < 20; ++i) {
    const hdc::h1::TickReport r = loop.step();
    REQUIRE(r.policy_ran);
    REQUIRE(policy.last_status() == hdc::Status::Ok);
  }
}
