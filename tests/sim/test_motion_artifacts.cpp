// Retargeting artifacts (motion_artifacts.h) and per-motion frame rates of motion folders:
// artifacts are deterministic, the leg artifact really moves the feet by FK (checked with our own
// FK loop, not the module's measure), the frame count follows the drawn fps, overshoot passes a
// spec limit yet stays readable; hdc-motions --artifacts 0 writes what it wrote without the flag;
// a manifest's per-motion "fps" is the rate a motion is loaded at, and a bad one is refused
// naming the manifest and the motion.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "hdc/error.h"
#include "hdc/kinematics.h"
#include "motion_artifacts.h"
#include "motion_gen.h"
#include "run_tool.h"
#include "sim_fixture.h"
#include "tool_support.h"

namespace fs = std::filesystem;
using namespace hdc::sim;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(HDC_BINARY_DIR) / "test_motion_artifacts" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// One clean generated motion (short), made once.
const GeneratedMotion& clean_motion() {
  static const GeneratedMotion g = [] {
    MotionGenOptions o;
    o.min_seconds = 6, o.max_seconds = 7;
    MotionGenerator gen(hdc::RobotSpec::load(default_spec_path()), default_scene_path(), o);
    return gen.generate(3, MotionSplit::Train, 0);
  }();
  return g;
}

// Every artifact off; a test turns on the one it checks.
MotionArtifactOptions none() {
  MotionArtifactOptions o;
  o.trim_probability = o.frozen_root_probability = o.leg_motion_probability = o.jitter_probability =
      o.overshoot_probability = 0;
  o.fps_choices = {30};
  return o;
}

// Worst horizontal slide of a sole from frame 0, by our own FK loop.
double foot_slide(const hdc::MotionClip& c) {
  const auto robot = hdc_test::robot();
  const auto& spec = robot->spec();
  hdc::Kinematics kin(robot);
  const int feet[2] = {robot->frame_index(spec.feet.left), robot->frame_index(spec.feet.right)};
  Eigen::Vector3d p0[2];
  double worst = 0;
  for (int k = 0; k < c.num_frames(); ++k) {
    kin.forward(c.root_pos[static_cast<size_t>(k)], c.root_quat[static_cast<size_t>(k)], c.q.col(k));
    for (int f = 0; f < 2; ++f) {
      const Eigen::Vector3d p = kin.position(feet[f]) + kin.rotation(feet[f]) * spec.feet.sole_offset;
      if (k == 0) p0[f] = p;
      worst = std::max(worst, (p - p0[f]).head<2>().norm());
    }
  }
  return worst;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace

TEST_CASE("motion artifacts: the same seed gives the same clip, another seed another", "[motion_artifacts]") {
  const GeneratedMotion& g = clean_motion();
  REQUIRE(g.quality.ok);
  const auto a = apply_motion_artifacts(g.clip, hdc_test::robot(), 42);
  const auto b = apply_motion_artifacts(g.clip, hdc_test::robot(), 42);
  const auto c = apply_motion_artifacts(g.clip, hdc_test::robot(), 43);
  REQUIRE(a.clip.num_frames() == b.clip.num_frames());
  CHECK(a.clip.fps == b.clip.fps);
  CHECK(a.clip.q == b.clip.q);
  for (int k = 0; k < a.clip.num_frames(); ++k) {
    CHECK(a.clip.root_pos[static_cast<size_t>(k)] == b.clip.root_pos[static_cast<size_t>(k)]);
    CHECK(a.clip.root_quat[static_cast<size_t>(k)].coeffs() == b.clip.root_quat[static_cast<size_t>(k)].coeffs());
  }
  CHECK(a.report.max_foot_slide_m == b.report.max_foot_slide_m);
  CHECK_FALSE((a.clip.num_frames() == c.clip.num_frames() && a.clip.q == c.clip.q));
  // Everything off at the clip's own rate: the clip itself.
  const auto same = apply_motion_artifacts(g.clip, hdc_test::robot(), 42, none());
  CHECK(same.clip.q == g.clip.q);
  CHECK(same.clip.num_frames() == g.clip.num_frames());
}

TEST_CASE("motion artifacts: frozen root + leg motion slides and lifts the feet by FK", "[motion_artifacts]") {
  const GeneratedMotion& g = clean_motion();
  CHECK(foot_slide(g.clip) < 0.01);  // the generator plants the feet
  MotionArtifactOptions o = none();
  o.frozen_root_probability = 1;
  o.leg_motion_probability = 1;
  for (uint64_t seed : {1, 2, 3}) {
    const auto a = apply_motion_artifacts(g.clip, hdc_test::robot(), seed, o);
    INFO("seed " << seed << " target " << a.report.target_foot_slide_m);
    REQUIRE(a.report.frozen_root);
    REQUIRE(a.report.leg_motion);
    for (int k = 1; k < a.clip.num_frames(); ++k)
      REQUIRE(a.clip.root_pos[static_cast<size_t>(k)] == a.clip.root_pos[0]);
    const double slide = foot_slide(a.clip);
    CHECK(slide > 0.1);
    CHECK(slide == Approx(a.report.max_foot_slide_m).margin(1e-9));
    CHECK(a.report.max_foot_slide_m <= o.foot_slide_max_m + 1e-6);
    CHECK(a.report.max_foot_lift_m <= o.foot_lift_max_m + 1e-6);
    // The legs stay inside their limits (no overshoot asked for).
    CHECK(a.report.max_overshoot_rad <= 0);
  }
}

TEST_CASE("motion artifacts: abrupt start and frame rate set the frame count", "[motion_artifacts]") {
  const GeneratedMotion& g = clean_motion();
  for (double fps : {24.0, 30.0, 60.0, 120.0}) {
    MotionArtifactOptions o = none();
    o.trim_probability = 1;
    o.fps_choices = {fps};
    const auto a = apply_motion_artifacts(g.clip, hdc_test::robot(), 9, o);
    INFO("fps " << fps);
    CHECK(a.clip.fps == fps);
    CHECK(a.report.fps == fps);
    CHECK(a.report.trimmed_s >= 0.5 - 1.0 / g.clip.fps);
    CHECK(a.report.trimmed_s <= 3.0);
    const int want = static_cast<int>(std::floor((g.clip.duration() - a.report.trimmed_s) * fps + 1e-9)) + 1;
    CHECK(a.clip.num_frames() == want);
    CHECK(a.report.frames == want);
    for (const auto& r : a.clip.root_quat) REQUIRE(std::abs(r.norm() - 1) < 1e-9);
    // It starts mid-motion: the first frame is the clean clip's frame at trimmed_s.
    const int k0 = static_cast<int>(std::lround(a.report.trimmed_s * g.clip.fps));
    CHECK((a.clip.q.col(0) - g.clip.q.col(k0)).norm() < 1e-9);
  }
}

TEST_CASE("motion artifacts: overshoot passes a spec limit and the CSV stays readable", "[motion_artifacts]") {
  const GeneratedMotion& g = clean_motion();
  MotionArtifactOptions o = none();
  o.overshoot_probability = 1;
  const auto a = apply_motion_artifacts(g.clip, hdc_test::robot(), 5, o);
  REQUIRE(a.report.overshoot);
  REQUIRE_FALSE(a.report.overshoot_joints.empty());
  const auto& spec = hdc_test::robot()->spec();
  double excess = 0;
  for (int j = 0; j < spec.num_joints(); ++j) {
    const auto& js = spec.joints[static_cast<size_t>(j)];
    excess = std::max({excess, a.clip.q.row(j).maxCoeff() - js.upper, js.lower - a.clip.q.row(j).minCoeff()});
  }
  CHECK(excess > 0.01);
  CHECK(excess <= 0.15 + 1e-9);
  CHECK(excess == Approx(a.report.max_overshoot_rad));
  const fs::path dir = scratch("overshoot");
  hdc::write_motion_csv((dir / "m.csv").string(), a.clip);
  CHECK(hdc::read_motion_csv((dir / "m.csv").string(), spec.num_joints()).num_frames() == a.clip.num_frames());
  CHECK_THROWS_AS(apply_motion_artifacts(g.clip, hdc_test::robot(), 5, [] {
                    MotionArtifactOptions bad;
                    bad.overshoot_max_rad = 1;
                    return bad;
                  }()),
                  hdc::Error);
}

TEST_CASE("motions manifest: a per-motion fps is the rate the motion loads at", "[sim][tools]") {
  const fs::path dir = scratch("fps");
  const std::string src = HDC_SOURCE_DIR "/examples/motions/train_00000_punch.csv";
  fs::copy_file(src, dir / "a.csv");
  fs::copy_file(src, dir / "b.csv");
  const auto write_manifest = [&](const nlohmann::json& b_fps) {
    nlohmann::json b = {{"file", "b.csv"}};
    if (!b_fps.is_null()) b["fps"] = b_fps;
    std::ofstream(dir / "manifest.json") << nlohmann::json{{"format", "hdc-motions-v1"}, {"fps", 30},
                                                           {"motions", {{{"file", "a.csv"}}, b}}}.dump();
  };
  write_manifest(60);
  const auto files = list_motion_files(dir.string());
  REQUIRE(files.size() == 2);
  CHECK(files[0].fps == 30);
  CHECK(files[1].fps == 60);
  const auto motions = load_motions(files, hdc_test::robot());
  const int frames = hdc::read_motion_csv(src, 19).num_frames();
  CHECK(motions[0].duration() == Approx((frames - 1) / 30.0).margin(0.021));
  CHECK(motions[1].duration() == Approx((frames - 1) / 60.0).margin(0.021));
  // Without a per-motion fps: the top-level one.
  write_manifest(nullptr);
  CHECK(list_motion_files(dir.string())[1].fps == 30);
  // A bad one: refused naming the manifest and the motion.
  for (const nlohmann::json& bad : {nlohmann::json(0), nlohmann::json(20000), nlohmann::json("60"), nlohmann::json(-1)}) {
    write_manifest(bad);
    INFO(bad.dump());
    try {
      (void)list_motion_files(dir.string());
      FAIL("accepted");
    } catch (const hdc::Error& e) {
      const std::string msg = e.what();
      CHECK(msg.find((dir / "manifest.json").string()) != std::string::npos);
      CHECK(msg.find("'b.csv'") != std::string::npos);
      CHECK(msg.find("fps") != std::string::npos);
    }
  }
  fs::remove_all(dir);
}

TEST_CASE("tools: hdc-motions --artifacts 0 writes what it wrote without it, 1 marks every motion", "[sim][tools]") {
  const fs::path dir = scratch("tool");
  const std::string gen = " --split train --seed 5 --count 3 --min-seconds 4 --max-seconds 6";
  auto [rc0, out0] = hdc_test::run_tool("hdc-motions", "--out " + (dir / "plain").string() + gen);
  INFO(out0);
  REQUIRE(rc0 == 0);
  auto [rc1, out1] = hdc_test::run_tool("hdc-motions", "--out " + (dir / "zero").string() + gen + " --artifacts 0");
  INFO(out1);
  REQUIRE(rc1 == 0);
  auto manifest = [](const fs::path& p) {
    nlohmann::json m = nlohmann::json::parse(slurp(p / "manifest.json"));
    m.erase("generation_wall_s");
    return m;
  };
  CHECK(manifest(dir / "plain") == manifest(dir / "zero"));
  for (const auto& e : fs::directory_iterator(dir / "plain"))
    if (e.path().extension() == ".csv") CHECK(slurp(e.path()) == slurp(dir / "zero" / e.path().filename()));

  auto [rc2, out2] = hdc_test::run_tool("hdc-motions", "--out " + (dir / "art").string() + gen + " --artifacts 1");
  INFO(out2);
  REQUIRE(rc2 == 0);
  const nlohmann::json m = manifest(dir / "art");
  CHECK(m["artifact_motions"] == 3);
  const auto files = list_motion_files((dir / "art").string());
  REQUIRE(files.size() == 3);
  for (size_t i = 0; i < 3; ++i) {
    const auto& e = m["motions"][i];
    REQUIRE(e.contains("artifacts"));
    CHECK(e["fps"] == e["artifacts"]["fps"]);
    CHECK(files[i].fps == e["fps"].get<double>());
    CHECK(hdc::read_motion_csv(files[i].path, 19, files[i].fps).num_frames() == e["frames"].get<int>());
  }
  CHECK(load_motions(files, hdc_test::robot()).size() == 3);
  auto [rc3, out3] = hdc_test::run_tool("hdc-motions", "--out " + (dir / "bad").string() + gen + " --artifacts 1.5");
  CHECK(rc3 == 2);
  CHECK(out3.find("--artifacts needs a number in [0, 1]") != std::string::npos);
  // A single CSV's rate: --fps, range-checked.
  auto [rc4, out4] = hdc_test::run_tool("hdc-track", "--policy reference_pd --motion " + files[0].path + " --fps 0");
  CHECK(rc4 == 2);
  CHECK(out4.find("--fps needs a number in [1, 10000]") != std::string::npos);
  fs::remove_all(dir);
}
