// The oracle's reference conditioner (reference_conditioner.h) on a raw reference like a
// retargeting output: a frozen root with flailing legs, joints past their limits, a start far
// from home. The conditioned reference keeps the feet planted, the CoM inside the support
// polygon and the joints inside their limits; the oracle stays up on it where it falls on the
// raw clip.
#include <catch2/catch.hpp>

#include <cmath>

#include "motion_artifacts.h"
#include "motion_gen.h"
#include "oracle_policy.h"
#include "reference_conditioner.h"
#include "sim_fixture.h"
#include "stance.h"
#include "track.h"

using namespace hdc::sim;
using hdc_test::robot;
using hdc_test::sim_model;

namespace {

int joint(const char* name) {
  const int j = robot()->spec().joint_index(name);
  REQUIRE(j >= 0);
  return j;
}

// The root frozen at the standing height while the legs swing (feet slide and lift), both arms
// punch fast, the left elbow overshoots its upper limit, and the first frame is far from home.
hdc::MotionClip flailing_clip(double seconds) {
  hdc::MotionClip c;
  const int n = static_cast<int>(seconds * 30) + 1;
  c.q.resize(19, n);
  const Eigen::VectorXd home = robot()->spec().home_q();
  const double elbow_hi = robot()->spec().joints[static_cast<std::size_t>(joint("left_elbow_joint"))].upper;
  for (int i = 0; i < n; ++i) {
    const double t = i / 30.0, s = std::sin(2 * M_PI * 0.8 * t + 0.7), u = std::sin(2 * M_PI * 1.3 * t);
    c.root_pos.emplace_back(0, 0, 0.9786);
    c.root_quat.emplace_back(1, 0, 0, 0);
    Eigen::VectorXd q = home;
    q[joint("left_hip_pitch_joint")] = -0.4 + 0.7 * s;
    q[joint("left_knee_joint")] = 0.8 + 0.6 * s;
    q[joint("left_hip_roll_joint")] = 0.3 * u;
    q[joint("left_hip_yaw_joint")] = 0.43;
    q[joint("right_hip_pitch_joint")] = -0.4 - 0.6 * u;
    q[joint("right_knee_joint")] = 0.9 + 0.5 * u;
    q[joint("right_ankle_joint")] = -0.4 + 0.3 * s;
    q[joint("left_shoulder_pitch_joint")] = -1.0 * std::max(0.0, u);
    q[joint("right_shoulder_pitch_joint")] = -1.0 * std::max(0.0, -u);
    q[joint("left_elbow_joint")] = elbow_hi + 0.1 * std::abs(s);
    q[joint("torso_joint")] = 0.4 * s;
    c.q.col(i) = q;
  }
  return c;
}

// Home legs, arms waving inside their limits: a reference the robot can stand in as it is.
hdc::MotionClip standable_clip(double seconds) {
  hdc::MotionClip c;
  const int n = static_cast<int>(seconds * 30) + 1;
  c.q.resize(19, n);
  const auto& spec = robot()->spec();
  for (int i = 0; i < n; ++i) {
    c.root_pos.push_back(spec.home_root_pos);
    c.root_quat.push_back(spec.home_root_quat);
    Eigen::VectorXd q = spec.home_q();
    q[joint("left_shoulder_pitch_joint")] = -0.5 * std::sin(M_PI * i / 30.0);
    c.q.col(i) = q;
  }
  return c;
}

// The worst of a conditioned reference: foot distance from the solver's targets (home stance),
// CoM margin inside the home support polygon, joint-limit excess.
struct StanceCheck {
  double foot = 0, margin = 1, limit = 0;
};
StanceCheck check_stance(const hdc::ReferenceMotion& out) {
  static StanceSolver S(robot()->spec(), sim_model()->model(), "test");
  StanceCheck c;
  for (int k = 0; k < out.num_frames(); ++k) {
    const hdc::MotionSample& f = out.frame(k);
    S.set_pose(f.root_pos, f.root_quat, f.q);
    S.forward();
    for (std::size_t i = 0; i < S.foot_body.size(); ++i)
      c.foot = std::max(c.foot, (S.body_pos(S.foot_body[i]) - S.foot_pos[i]).norm());
    c.margin = std::min(c.margin, S.home_polygon.inside_distance(S.com().head<2>()));
    for (int j = 0; j < S.nj; ++j) c.limit = std::max({c.limit, f.q[j] - S.upper[j], S.lower[j] - f.q[j]});
  }
  return c;
}

}  // namespace

TEST_CASE("conditioner: frozen root, flailing legs -> feet planted, CoM inside, limits kept", "[conditioner]") {
  const auto& spec = robot()->spec();
  const hdc::ReferenceMotion raw(flailing_clip(4.0), robot(), 0.02);
  ReferenceConditioner cond(spec, sim_model()->model());
  const hdc::ReferenceMotion& out = cond.condition(raw, spec.home_root_pos, spec.home_root_quat, spec.home_q());
  const ConditionerReport& r = cond.report();
  CHECK_FALSE(r.pass_through);
  CHECK(r.raw_foot_slide_m > 0.1);  // the raw clip really is infeasible
  CHECK(r.raw_foot_lift_m > 0.05);
  CHECK(r.raw_limit_overshoot_rad > 0.05);
  REQUIRE(out.num_frames() == raw.num_frames());
  REQUIRE(std::abs(out.dt() - raw.dt()) < 1e-12);

  const StanceCheck c = check_stance(out);
  CHECK(c.foot < 0.01);
  CHECK(c.margin > 0.01);
  CHECK(c.limit <= 1e-9);
  // It starts where the robot is (home) and ends up tracking the raw arms.
  CHECK((out.frame(0).q - spec.home_q()).cwiseAbs().maxCoeff() < 1e-3);
  const int k = out.num_frames() - 10, sp = joint("right_shoulder_pitch_joint");
  CHECK(std::abs(out.frame(k).q[sp] - raw.frame(k).q[sp]) < 0.1);
}

TEST_CASE("conditioner: generated motions with every retargeting artifact -> feet planted, balance, limits", "[conditioner]") {
  const auto& spec = robot()->spec();
  MotionGenOptions go;
  go.min_seconds = 6;
  go.max_seconds = 8;
  MotionGenerator gen(spec, default_scene_path(), go);
  MotionArtifactOptions ao;  // every artifact on, the hardest fps choices
  ao.trim_probability = ao.frozen_root_probability = ao.leg_motion_probability = 1;
  ao.jitter_probability = ao.overshoot_probability = 1;
  ao.fps_choices = {24, 120};
  ReferenceConditioner cond(spec, sim_model()->model());
  for (int i = 0; i < 3; ++i) {
    const GeneratedMotion g = gen.generate(7, MotionSplit::Train, i);
    REQUIRE(g.quality.ok);
    const ArtifactMotion a = apply_motion_artifacts(g.clip, robot(), 100 + i, ao);
    const hdc::ReferenceMotion raw(a.clip, robot(), 0.02);
    const hdc::ReferenceMotion& out = cond.condition(raw, spec.home_root_pos, spec.home_root_quat, spec.home_q());
    INFO("motion " << g.name << ": fps " << a.report.fps << ", raw foot slide " << cond.report().raw_foot_slide_m);
    CHECK_FALSE(cond.report().pass_through);
    const StanceCheck c = check_stance(out);
    CHECK(c.foot < 0.01);
    CHECK(c.margin > 0.01);
    CHECK(c.limit <= 1e-9);
  }
}

TEST_CASE("conditioner: a standable reference passes through unchanged", "[conditioner]") {
  const auto& spec = robot()->spec();
  const hdc::ReferenceMotion raw(standable_clip(2.0), robot(), 0.02);
  ReferenceConditioner cond(spec, sim_model()->model());
  const hdc::ReferenceMotion& out = cond.condition(raw, spec.home_root_pos, spec.home_root_quat, spec.home_q());
  CHECK(cond.report().pass_through);
  CHECK(&out == &raw);
  // Started elsewhere (feet 10 cm to the side), the same clip is conditioned.
  cond.condition(raw, spec.home_root_pos + Eigen::Vector3d(0, 0.1, 0), spec.home_root_quat, spec.home_q());
  CHECK_FALSE(cond.report().pass_through);
}

TEST_CASE("conditioner: bad options are refused by name", "[conditioner]") {
  ConditionerOptions o;
  o.blend_seconds = -1;
  CHECK_THROWS_WITH(o.validate(), Catch::Contains("blend_seconds"));
  o = ConditionerOptions{};
  o.balance_passes = 0;
  CHECK_THROWS_WITH(ReferenceConditioner(robot()->spec(), sim_model()->model(), o), Catch::Contains("balance_passes"));
}

TEST_CASE("episodes start at home when the first frame cannot be stood in", "[conditioner]") {
  const auto& spec = robot()->spec();
  Sim sim(sim_model(), SimOptions{});
  const hdc::ReferenceMotion flail(flailing_clip(1.0), robot(), 0.02), stand(standable_clip(1.0), robot(), 0.02);
  CHECK(sim.reset_to_reference(stand.frame(0)));
  CHECK_FALSE(sim.reset_to_reference(flail.frame(0)));
  CHECK((sim.state().q - spec.home_q()).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("oracle stays up on a frozen-root clip with flailing legs, and falls following it raw", "[conditioner][oracle]") {
  const hdc::ReferenceMotion raw(flailing_clip(4.0), robot(), 0.02);
  Sim sim(sim_model(), SimOptions{});
  OraclePolicy conditioned(sim_model(), raw);
  const MotionResult up = track_motion(sim, conditioned, raw, "flailing").metrics;
  CHECK(up.success);
  CHECK(up.sums.mpjpe_mm() < 80);
  OracleConfig cfg = oracle_config_for(*sim_model());
  cfg.condition_reference = false;
  OraclePolicy raw_oracle(sim_model(), raw, cfg);
  CHECK_FALSE(track_motion(sim, raw_oracle, raw, "flailing").metrics.success);
}
