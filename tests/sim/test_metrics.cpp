// PHC metric definitions on synthetic trajectories with known answers.
#include <catch2/catch.hpp>

#include <cmath>

#include "hdc/error.h"
#include "metrics.h"

using hdc::sim::MotionScorer;
using hdc::sim::pool;

namespace {
// Reference: 3 bodies standing still, pelvis at z = 1.
Eigen::Matrix3Xd still_ref() {
  Eigen::Matrix3Xd r(3, 3);
  r << 0, 0.1, -0.1,  //
      0, 0.2, -0.2,   //
      1, 1.3, 0.7;
  return r;
}
}  // namespace

TEST_CASE("metrics: constant global offset gives E_g = offset, E_mpjpe = vel = acc = 0", "[metrics]") {
  MotionScorer s(3);
  s.reset("offset", 10);
  const Eigen::Matrix3Xd ref = still_ref();
  Eigen::Matrix3Xd robot = ref;
  robot.row(0).array() += 0.03;  // 30 mm along x, every body
  for (int t = 0; t < 10; ++t) REQUIRE(s.add_frame(robot, ref));
  const auto& r = s.finish();
  CHECK(r.success);
  CHECK(r.frames == 10);
  CHECK(r.sums.mpjpe_g_mm() == Approx(30.0));
  CHECK(r.sums.mpjpe_mm() == Approx(0.0).margin(1e-9));
  CHECK(r.sums.vel_mm() == Approx(0.0).margin(1e-9));
  CHECK(r.sums.acc_mm() == Approx(0.0).margin(1e-9));
  CHECK(r.sums.n_vel == 9);
  CHECK(r.sums.n_acc == 8);
}

TEST_CASE("metrics: one displaced body, root-relative error and per-frame vel/acc", "[metrics]") {
  // Body 1 moves 1 mm per frame along y in the robot only: E_vel = 1/3 mm/frame (mean over 3
  // bodies), E_acc = 0, E_g = E_mpjpe = mean over t of t/3 mm.
  const int T = 5;
  MotionScorer s(3);
  s.reset("drift", T);
  const Eigen::Matrix3Xd ref = still_ref();
  for (int t = 0; t < T; ++t) {
    Eigen::Matrix3Xd robot = ref;
    robot(1, 1) += 0.001 * t;
    s.add_frame(robot, ref);
  }
  const auto& r = s.finish();
  CHECK(r.sums.mpjpe_g_mm() == Approx((0 + 1 + 2 + 3 + 4) / 5.0 / 3.0));
  CHECK(r.sums.mpjpe_mm() == Approx(r.sums.mpjpe_g_mm()));
  CHECK(r.sums.vel_mm() == Approx(1.0 / 3.0));
  CHECK(r.sums.acc_mm() == Approx(0.0).margin(1e-9));
}

TEST_CASE("metrics: pelvis offset only moves E_mpjpe of the other bodies", "[metrics]") {
  // Robot pelvis 20 mm too high, others exact: E_g = 20/3, root-relative: the 2 other bodies
  // are 20 mm off relative to the pelvis, the pelvis itself 0 → 40/3.
  MotionScorer s(3);
  s.reset("pelvis", 1);
  const Eigen::Matrix3Xd ref = still_ref();
  Eigen::Matrix3Xd robot = ref;
  robot(2, 0) += 0.02;
  s.add_frame(robot, ref);
  const auto& r = s.finish();
  CHECK(r.sums.mpjpe_g_mm() == Approx(20.0 / 3));
  CHECK(r.sums.mpjpe_mm() == Approx(40.0 / 3));
  CHECK(r.sums.n_vel == 0);
  CHECK(std::isnan(r.sums.vel_mm()));
}

TEST_CASE("metrics: acceleration of a parabola", "[metrics]") {
  // Robot x = c t² (c = 2 mm/frame²) for every body, reference still: Δ²p = 2c = 4 mm/frame².
  MotionScorer s(3);
  s.reset("parabola", 6);
  const Eigen::Matrix3Xd ref = still_ref();
  for (int t = 0; t < 6; ++t) {
    Eigen::Matrix3Xd robot = ref;
    robot.row(0).array() += 0.002 * t * t;
    s.add_frame(robot, ref);
  }
  const auto& r = s.finish();
  CHECK(r.sums.acc_mm() == Approx(4.0));
  CHECK(r.sums.n_acc == 4);
  // Δp_t = c(2t + 1): mean over t = 0..4 of 2(2t+1) = 2·5 = 10 mm/frame.
  CHECK(r.sums.vel_mm() == Approx(10.0));
}

TEST_CASE("metrics: failure by mean distance and by pelvis height", "[metrics]") {
  const Eigen::Matrix3Xd ref = still_ref();
  {
    MotionScorer s(3);
    s.reset("far", 10);
    Eigen::Matrix3Xd robot = ref;
    REQUIRE(s.add_frame(robot, ref));
    robot.row(0).array() += 0.49;  // mean distance 0.49 m: still fine
    REQUIRE(s.add_frame(robot, ref));
    robot.row(0).array() += 0.02;  // 0.51 m: fails at frame 2, which is still scored
    CHECK_FALSE(s.add_frame(robot, ref));
    CHECK_FALSE(s.add_frame(robot, ref));  // ignored after the failure
    const auto& r = s.finish();
    CHECK_FALSE(r.success);
    CHECK(r.fail_frame == 2);
    CHECK(r.frames == 3);
  }
  {
    MotionScorer s(3);
    s.reset("fallen", 3);
    Eigen::Matrix3Xd robot = ref;
    robot.row(2).array() -= 0.51;  // pelvis at 0.49 m, mean distance 0.51 > 0.5 as well
    robot(2, 1) = ref(2, 1);       // keep the mean distance below 0.5: only the height fails
    robot(2, 2) = ref(2, 2);
    CHECK_FALSE(s.add_frame(robot, ref));
    CHECK(s.finish().fail_frame == 0);
  }
  {
    MotionScorer s(3);
    s.reset("short", 4);  // only 3 of 4 frames scored: not a success
    for (int t = 0; t < 3; ++t) s.add_frame(ref, ref);
    CHECK_FALSE(s.finish().success);
  }
}

TEST_CASE("metrics: pooling is frame-weighted over all and over successful motions", "[metrics]") {
  const Eigen::Matrix3Xd ref = still_ref();
  std::vector<hdc::sim::MotionResult> results;
  MotionScorer s(3);
  // Motion A: 2 frames at 10 mm, succeeds. Motion B: 6 frames at 40 mm, succeeds.
  // Motion C: fails at its first frame (0.6 m off).
  for (auto [frames, off] : {std::pair<int, double>{2, 0.01}, {6, 0.04}}) {
    s.reset("m", frames);
    Eigen::Matrix3Xd robot = ref;
    robot.row(1).array() += off;
    for (int t = 0; t < frames; ++t) s.add_frame(robot, ref);
    results.push_back(s.finish());
  }
  s.reset("c", 5);
  Eigen::Matrix3Xd robot = ref;
  robot.row(1).array() += 0.6;
  s.add_frame(robot, ref);
  results.push_back(s.finish());

  const auto p = pool(results);
  CHECK(p.motions == 3);
  CHECK(p.successes == 2);
  CHECK(p.success_rate == Approx(2.0 / 3));
  CHECK(p.succ.mpjpe_g_mm() == Approx((2 * 10.0 + 6 * 40.0) / 8));  // 32.5, not (10+40)/2
  CHECK(p.all.mpjpe_g_mm() == Approx((2 * 10.0 + 6 * 40.0 + 600.0) / 9));
  CHECK(p.succ.n_vel == 1 + 5);
}

TEST_CASE("metrics: wrong body count is an error, non-finite robot is a failure", "[metrics]") {
  MotionScorer s(3);
  s.reset("bad", 2);
  Eigen::Matrix3Xd two = Eigen::Matrix3Xd::Zero(3, 2);
  CHECK_THROWS_AS(s.add_frame(two, two), hdc::Error);
  Eigen::Matrix3Xd robot = still_ref();
  robot(0, 1) = std::nan("");
  CHECK_FALSE(s.add_frame(robot, still_ref()));
  CHECK(s.finish().fail_frame == 0);
  CHECK_THROWS_AS(MotionScorer(0), hdc::Error);
}
