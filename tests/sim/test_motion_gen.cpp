// Procedural motions: limits, planted feet, balance and determinism, checked with the URDF
// kinematics (hdc::Kinematics) — independently of the MuJoCo model the generator solves on.
#include <catch2/catch.hpp>

#include <algorithm>
#include <string>

#include "hdc/error.h"
#include "hdc/kinematics.h"
#include "motion_gen.h"

using namespace hdc;
using namespace hdc::sim;

namespace {

const std::string kSpec = std::string(HDC_SOURCE_DIR) + "/robots/h1/h1.json";
const std::string kScene = std::string(HDC_SOURCE_DIR) + "/robots/h1/h1.xml";

MotionGenOptions short_motions() {
  MotionGenOptions o;
  o.min_seconds = 5;
  o.max_seconds = 7;
  return o;
}

// Whole-body checks of one generated motion with the URDF model.
void check_motion(const GeneratedMotion& g, const RobotSpec& spec, const SupportPolygon& poly, double com_margin) {
  INFO(g.name << ": " << g.quality.failure);
  REQUIRE(g.quality.ok);
  const auto& clip = g.clip;
  REQUIRE(clip.num_frames() == static_cast<int>(std::lround(g.duration * clip.fps)) + 1);
  Kinematics kin(RobotModel::load(kSpec));
  const auto& model = kin.model();
  const int feet[2] = {model.frame_index("left_ankle_link"), model.frame_index("right_ankle_link")};
  REQUIRE(feet[0] >= 0);
  REQUIRE(feet[1] >= 0);
  kin.forward(spec.home_root_pos, spec.home_root_quat, spec.home_q());
  const Eigen::Vector3d foot0[2] = {kin.position(feet[0]), kin.position(feet[1])};
  const Eigen::Matrix3d foot_r0[2] = {kin.rotation(feet[0]), kin.rotation(feet[1])};
  double worst_foot = 0, worst_rot = 0, worst_com = 1e9, worst_limit = 0;
  for (int k = 0; k < clip.num_frames(); ++k) {
    const Eigen::VectorXd q = clip.q.col(k);
    for (int j = 0; j < spec.num_joints(); ++j) {
      const auto& js = spec.joints[static_cast<std::size_t>(j)];
      worst_limit = std::max({worst_limit, q[j] - js.upper, js.lower - q[j]});
    }
    kin.forward(clip.root_pos[static_cast<std::size_t>(k)], clip.root_quat[static_cast<std::size_t>(k)], q);
    for (int f = 0; f < 2; ++f) {
      worst_foot = std::max(worst_foot, (kin.position(feet[f]) - foot0[f]).norm());
      const Eigen::AngleAxisd d(kin.rotation(feet[f]) * foot_r0[f].transpose());
      worst_rot = std::max(worst_rot, std::abs(d.angle()));
    }
    worst_com = std::min(worst_com, poly.inside_distance(kin.center_of_mass().head<2>()));
  }
  CHECK(worst_limit <= 1e-9);
  CHECK(worst_foot < 0.002);  // soles planted within 2 mm
  CHECK(worst_rot < 0.005);
  // The URDF and MJCF carry the same inertials: the CoM margin holds on both models.
  CHECK(worst_com > com_margin - 0.003);
  // Starts and ends in the home pose.
  for (int k : {0, clip.num_frames() - 1}) {
    CHECK((clip.q.col(k) - spec.home_q()).cwiseAbs().maxCoeff() < 1e-6);
    CHECK((clip.root_pos[static_cast<std::size_t>(k)] - spec.home_root_pos).norm() < 1e-6);
  }
}

}  // namespace

TEST_CASE("motion generator: every family yields valid motions", "[motion_gen]") {
  const RobotSpec spec = RobotSpec::load(kSpec);
  const auto opt = short_motions();
  MotionGenerator gen(spec, kScene, opt);
  REQUIRE(motion_families().size() >= 10);
  int index = 0;
  for (const auto& family : motion_families()) {
    const auto split = std::find(holdout_families().begin(), holdout_families().end(), family) != holdout_families().end()
                           ? MotionSplit::Holdout
                           : MotionSplit::Train;
    const GeneratedMotion g = gen.generate(7, split, index++, {family});
    REQUIRE(g.segments.size() >= 1);
    CHECK(g.segments.front().family == family);
    CHECK(g.duration >= opt.min_seconds - 1e-9);
    CHECK(g.duration <= opt.max_seconds + 1e-9);
    check_motion(g, spec, gen.support_polygon(), opt.com_margin);
  }
}

TEST_CASE("motion generator: knee bends lower the pelvis with the feet planted", "[motion_gen]") {
  const RobotSpec spec = RobotSpec::load(kSpec);
  MotionGenerator gen(spec, kScene, short_motions());
  const GeneratedMotion g = gen.generate(3, MotionSplit::Train, 9, {"squat"});
  check_motion(g, spec, gen.support_polygon(), gen.options().com_margin);
  double min_z = 1e9;
  for (const auto& p : g.clip.root_pos) min_z = std::min(min_z, p.z());
  CHECK(min_z < spec.home_root_pos.z() - 0.03);
}

TEST_CASE("motion generator: deterministic for a seed, different across seeds and splits", "[motion_gen]") {
  const RobotSpec spec = RobotSpec::load(kSpec);
  MotionGenerator a(spec, kScene, short_motions()), b(spec, kScene, short_motions());
  const auto g1 = a.generate(11, MotionSplit::Train, 2);
  a.generate(12, MotionSplit::Val, 5);  // state left behind must not matter
  const auto g2 = a.generate(11, MotionSplit::Train, 2);
  const auto g3 = b.generate(11, MotionSplit::Train, 2);
  REQUIRE(g1.clip.num_frames() == g2.clip.num_frames());
  CHECK(g1.clip.q == g2.clip.q);
  CHECK(g1.clip.q == g3.clip.q);
  CHECK(g1.name == g3.name);
  const auto g4 = a.generate(11, MotionSplit::Val, 2);
  CHECK(g4.seed != g1.seed);
  const auto g5 = a.generate(13, MotionSplit::Train, 2);
  CHECK(g5.seed != g1.seed);
}

TEST_CASE("motion generator: splits keep held-out families apart", "[motion_gen]") {
  const auto train = split_families(MotionSplit::Train), val = split_families(MotionSplit::Val),
             hold = split_families(MotionSplit::Holdout);
  CHECK(train == val);
  CHECK(!hold.empty());
  for (const auto& h : hold) CHECK(std::find(train.begin(), train.end(), h) == train.end());
  CHECK(train.size() + hold.size() + opt_in_families().size() == motion_families().size());
  for (const auto& o : opt_in_families()) {  // drawn only when asked for
    CHECK(std::find(train.begin(), train.end(), o) == train.end());
    CHECK(std::find(hold.begin(), hold.end(), o) == hold.end());
  }
  CHECK(parse_motion_split("val") == MotionSplit::Val);
  CHECK_THROWS_AS(parse_motion_split("test"), Error);

  const RobotSpec spec = RobotSpec::load(kSpec);
  MotionGenerator gen(spec, kScene, short_motions());
  const auto g = gen.generate(1, MotionSplit::Holdout, 0);
  for (const auto& s : g.segments) CHECK(std::find(hold.begin(), hold.end(), s.family) != hold.end());
  // Tempo bands: train draws outside the middle fifth of each tempo range, val inside it.
  const auto tr = gen.generate(1, MotionSplit::Train, 2, {"drum"}), va = gen.generate(1, MotionSplit::Val, 2, {"drum"});
  auto freq = [](const GeneratedMotion& m) {
    for (const auto& kv : m.segments.front().params)
      if (kv.first == "freq_hz") return kv.second;
    return -1.0;
  };
  const double lo = 1.2, hi = 2.8, mid_lo = lo + 0.4 * (hi - lo), mid_hi = lo + 0.6 * (hi - lo);
  CHECK((freq(tr) < mid_lo || freq(tr) >= mid_hi));
  CHECK((freq(va) >= mid_lo && freq(va) <= mid_hi));
  CHECK_THROWS_AS(gen.generate(1, MotionSplit::Train, 0, {"moonwalk"}), Error);
}

TEST_CASE("motion generator: clearance and balance probes", "[motion_gen]") {
  const RobotSpec spec = RobotSpec::load(kSpec);
  MotionGenerator gen(spec, kScene, short_motions());
  const Eigen::VectorXd home = spec.home_q();
  CHECK(gen.arm_clearance(spec.home_root_pos, spec.home_root_quat, home) >= gen.options().clearance);
  // A straight arm hanging at the side touches the thigh.
  Eigen::VectorXd q = home;
  q[spec.joint_index("left_elbow_joint")] = 1.57;
  CHECK(gen.arm_clearance(spec.home_root_pos, spec.home_root_quat, q) < 0);
  // MuJoCo's CoM agrees with the URDF kinematics.
  Kinematics kin(RobotModel::load(kSpec));
  kin.forward(spec.home_root_pos, spec.home_root_quat, home);
  CHECK((gen.center_of_mass(spec.home_root_pos, spec.home_root_quat, home) - kin.center_of_mass()).norm() < 1e-3);
  const auto& poly = gen.support_polygon();
  CHECK(poly.inside_distance(kin.center_of_mass().head<2>()) > 0.02);
  CHECK(poly.inside_distance(Eigen::Vector2d(0.5, 0.0)) < 0);
  MotionGenOptions bad;
  bad.max_seconds = 1;
  CHECK_THROWS_AS(MotionGenerator(spec, kScene, bad), Error);
  CHECK_THROWS_AS(MotionGenerator(spec, "/nonexistent/h1.xml"), Error);
  // The planted feet are the spec's; without a "feet" section the generator refuses.
  RobotSpec no_feet = spec;
  no_feet.has_feet = false;
  CHECK_THROWS_WITH(MotionGenerator(no_feet, kScene), Catch::Contains("\"feet\""));
  RobotSpec other_feet = spec;
  other_feet.feet.left = "left_foot";
  CHECK_THROWS_WITH(MotionGenerator(other_feet, kScene), Catch::Contains("no foot body 'left_foot'"));
}
