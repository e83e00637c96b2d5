// The privileged oracle keeps the H1 standing and tracking on the three demo motions, in the
// MuJoCo adapter (Sim: PD with clipping at every sim step, latency queue, DR), so nothing but
// the PD torques of its joint targets reaches the robot.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "demo_references.h"
#include "oracle_policy.h"
#include "sim_fixture.h"
#include "tool_support.h"
#include "track.h"

using namespace hdc::sim;
using hdc_test::robot;
using hdc_test::sim_model;

namespace {

DemoReferences& demos() {
  static DemoReferences d(robot()->spec());
  return d;
}

hdc::ReferenceMotion demo(DemoMotion m, double seconds) {
  return hdc::ReferenceMotion(demos().clip(m, seconds), robot(), 0.02);
}

// A DR setting with every term pinned: latency and mass scale fixed, the rest nominal.
SimOptions pinned(double latency_s, double mass_scale, double gain_scale, double torque_noise) {
  SimOptions o;
  o.dr.enabled = true;
  o.dr.friction_lo = o.dr.friction_hi = 1.0;
  o.dr.com_offset = 0.0;
  o.dr.mass_lo = o.dr.mass_hi = mass_scale;
  o.dr.gain_lo = o.dr.gain_hi = gain_scale;
  o.dr.torque_noise = torque_noise;
  o.dr.latency_lo_s = o.dr.latency_hi_s = latency_s;
  return o;
}

MotionResult track(SimPolicy& policy, const SimOptions& options, const hdc::ReferenceMotion& ref, uint64_t episode = 0) {
  Sim sim(sim_model(), options);
  return track_motion(sim, policy, ref, "demo", episode).metrics;
}

const DemoMotion kDemos[] = {DemoMotion::ArmWaves, DemoMotion::KneeBends, DemoMotion::BoxingTwist};

}  // namespace

TEST_CASE("oracle keeps the H1 up and on track on three demo motions", "[oracle]") {
  for (DemoMotion mo : kDemos) {
    INFO(demo_motion_name(mo));
    const auto ref = demo(mo, 5.0);
    OraclePolicy oracle(sim_model(), ref);
    // The whole-body slide/turn integrators stay at |λ| = 1 (up to finite-difference noise).
    CHECK(oracle.oracle().closed_loop_radius() < 1.0 + 1e-4);
    const MotionResult r = track(oracle, SimOptions{}, ref);
    CHECK(r.success);
    CHECK(r.frames == ref.num_frames());
    CHECK(r.sums.mpjpe_mm() < 15.0);    // measured 2–3 mm
    CHECK(r.sums.mpjpe_g_mm() < 20.0);  // the feed-forward holds the pelvis at the reference height
  }
}

TEST_CASE("oracle under 60 ms latency, 20 % heavier links, softer gains and torque noise", "[oracle]") {
  for (DemoMotion mo : {DemoMotion::KneeBends, DemoMotion::BoxingTwist}) {
    INFO(demo_motion_name(mo));
    const auto ref = demo(mo, 5.0);
    OraclePolicy oracle(sim_model(), ref);
    const MotionResult r = track(oracle, pinned(0.06, 1.2, 0.8, 0.1), ref);
    CHECK(r.success);
    CHECK(r.sums.mpjpe_mm() < 30.0);
  }
}

TEST_CASE("plain PD to the reference falls on the same motion (the check can fail)", "[oracle]") {
  const auto ref = demo(DemoMotion::ArmWaves, 5.0);
  ReferencePdPolicy pd(ref);
  CHECK_FALSE(track(pd, SimOptions{}, ref).success);
}

TEST_CASE("oracle rollouts are deterministic", "[oracle]") {
  const auto ref = demo(DemoMotion::BoxingTwist, 1.0);
  OraclePolicy a(sim_model(), ref), b(sim_model(), ref);
  CHECK((a.oracle().gain() - b.oracle().gain()).cwiseAbs().maxCoeff() == 0.0);
  const SimOptions o = pinned(0.03, 1.1, 1.0, 0.1);
  const MotionResult x = track(a, o, ref), y = track(b, o, ref);
  CHECK(x.sums.g == y.sums.g);
  CHECK(x.sums.l == y.sums.l);
}

TEST_CASE("oracle is available as --policy oracle", "[oracle]") {
  const auto ref = demo(DemoMotion::ArmWaves, 0.5);
  PolicyContext ctx{robot(), sim_model(), SimOptions{}};
  auto p = make_policy("oracle", ctx, ref);
  CHECK(p->name() == "oracle");
  CHECK(track(*p, SimOptions{}, ref).success);
}

TEST_CASE("oracle rejects bad configuration and input", "[oracle]") {
  const mjModel* m = sim_model()->model();
  OracleConfig bad = oracle_config_for(*sim_model());
  bad.joint_names[3] = "left_knee";
  CHECK_THROWS_WITH(Oracle(m, bad), Catch::Contains("left_knee"));
  bad = oracle_config_for(*sim_model());
  bad.kp.resize(5);
  CHECK_THROWS_AS(Oracle(m, bad), hdc::Error);
  // The feet come from the robot spec; a spec without them cannot run the oracle.
  const OracleConfig c = oracle_config_for(*sim_model());
  CHECK(c.left_foot == robot()->spec().feet.left);
  CHECK(c.right_foot == robot()->spec().feet.right);
  CHECK(c.sole_offset == robot()->spec().feet.sole_offset);
  hdc::RobotSpec no_feet = robot()->spec();
  no_feet.has_feet = false;
  no_feet.feet = {};
  CHECK_THROWS_WITH(oracle_config_for(RobotConfig::from_spec(no_feet)), Catch::Contains("\"feet\""));
  bad = oracle_config_for(*sim_model());
  bad.right_foot = "right_foot";
  CHECK_THROWS_WITH(Oracle(m, bad), Catch::Contains("'right_foot'"));
  bad.right_foot.clear();
  CHECK_THROWS_WITH(Oracle(m, bad), Catch::Contains("right_foot"));

  Oracle oracle(m, oracle_config_for(*sim_model()));
  mjData* d = mj_makeData(m);
  mj_resetDataKeyframe(m, d, mj_name2id(m, mjOBJ_KEY, "home"));
  mj_forward(m, d);
  CHECK_THROWS_WITH(oracle.reset(d, 1000), Catch::Contains("max_latency_steps"));
  oracle.reset(d);
  hdc::MotionSample ref;
  demos().sample(DemoMotion::ArmWaves, 0, ref);
  std::vector<double> a(19, 7.0);
  ref.q.resize(18);
  CHECK(oracle.act(m, d, ref, a.data()) == hdc::Status::Shape);
  demos().sample(DemoMotion::ArmWaves, 0, ref);
  ref.q[4] = std::nan("");
  CHECK(oracle.act(m, d, ref, a.data()) == hdc::Status::NonFinite);
  CHECK(a[0] == 7.0);  // untouched on error
  demos().sample(DemoMotion::ArmWaves, 0, ref);
  CHECK(oracle.act(m, d, ref, a.data()) == hdc::Status::Ok);
  // At home the targets are the home pose plus the gravity feed-forward: each knee carries half
  // the body weight (≈ 40 Nm of extension torque at kp 300 → a target ≈ 0.13 rad straighter).
  CHECK(a[3] < 0.75);
  CHECK(a[3] > 0.55);
  mj_deleteData(d);
}

TEST_CASE("oracle and demo references take the robot's facts from its spec", "[oracle]") {
  const hdc::RobotSpec& spec = robot()->spec();
  const OracleConfig c = oracle_config_for(*sim_model());
  REQUIRE(c.joint_names.size() == spec.joints.size());
  for (size_t j = 0; j < spec.joints.size(); ++j) {
    CHECK(c.joint_names[j] == spec.joints[j].name);
    CHECK(c.kp[static_cast<Eigen::Index>(j)] == spec.joints[j].kp);
    CHECK(c.kd[static_cast<Eigen::Index>(j)] == spec.joints[j].kd);
    CHECK(c.home_q[static_cast<Eigen::Index>(j)] == spec.joints[j].home);
  }
  CHECK(c.root_body == spec.root_body);
  CHECK(c.home_height == spec.home_root_pos.z());
  // The H1 values the oracle was tuned with (docs/oracle.md), so its rollouts stay the same.
  CHECK(c.home_height == 0.98);
  CHECK(c.kp[3] == 300.0);
  CHECK(c.kd[4] == 2.0);
  CHECK(c.home_q[2] == -0.4);
  CHECK(c.home_q[3] == 0.8);

  DemoReferences demos(spec);
  CHECK(demos.num_joints() == spec.num_joints());
  CHECK(demos.leg_length() == 0.8);  // h1.urdf: knee 0.4 m below the hip pitch axis, ankle 0.4 m below the knee
  hdc::MotionSample s;
  demos.sample(DemoMotion::ArmWaves, 0.0, s);  // at t = 0 the ramp is 0: the home pose
  CHECK(s.q == spec.home_q());
  CHECK(s.root_pos.z() == spec.home_root_pos.z());
  hdc::RobotSpec other = spec;
  other.joints[10].name = "waist_joint";
  CHECK_THROWS_WITH(DemoReferences(other), Catch::Contains("torso_joint"));
}
