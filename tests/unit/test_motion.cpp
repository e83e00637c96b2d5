// Motion files: CSV errors name line and column; write/read round trip; resampling to the
// control rate (slerp root), FK body positions, central-difference velocities, sampling.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "../alloc_counter.h"
#include "hdc/error.h"
#include "hdc/motion.h"

namespace {

const std::string kData = HDC_TEST_DATA_DIR;

std::shared_ptr<const hdc::RobotModel> h1() {
  static const auto model = hdc::RobotModel::load(std::string(HDC_SOURCE_DIR) + "/robots/h1/h1.json");
  return model;
}

void expect_error(const std::string& file, hdc::Status status, const std::string& fragment) {
  const std::string path = kData + "/" + file;
  try {
    hdc::read_motion_csv(path, 19);
    FAIL("no error for " << file);
  } catch (const hdc::Error& e) {
    INFO(e.what());
    CHECK(e.status() == status);
    CHECK(std::string(e.what()).find(fragment) != std::string::npos);
    CHECK(std::string(e.what()).find(path) != std::string::npos);
  }
}

// A test motion in the CSV schema: the pelvis walks along x and yaws, one arm waves.
hdc::MotionClip wave_clip(int frames, double fps) {
  hdc::MotionClip c;
  c.fps = fps;
  c.q.resize(19, frames);
  const Eigen::VectorXd home = h1()->spec().home_q();
  for (int f = 0; f < frames; ++f) {
    const double t = f / fps;
    c.root_pos.emplace_back(0.3 * t, 0.0, 0.98);
    c.root_quat.emplace_back(Eigen::AngleAxisd(0.5 * t, Eigen::Vector3d::UnitZ()));
    c.q.col(f) = home;
    c.q(11, f) = -0.8 * std::sin(2.0 * t);  // left shoulder pitch
    c.q(14, f) = 1.0 + 0.3 * std::sin(3.0 * t);  // left elbow
  }
  return c;
}

}  // namespace

TEST_CASE("motion csv: wrong column count names the line", "[motion]") {
  expect_error("motion_bad_columns.csv", hdc::Status::Shape, ":2: 27 columns, expected 26");
}

TEST_CASE("motion csv: NaN names line and column", "[motion]") {
  expect_error("motion_bad_nan.csv", hdc::Status::NonFinite, ":3: column 12: non-finite value 'nan'");
}

TEST_CASE("motion csv: zero quaternion names the line", "[motion]") {
  expect_error("motion_bad_zero_quat.csv", hdc::Status::Format, ":2: column 4: zero quaternion");
}

TEST_CASE("motion csv: non-unit quaternion and non-numbers are rejected", "[motion]") {
  expect_error("motion_bad_nonunit_quat.csv", hdc::Status::Format, ":1: column 4: quaternion norm 1.5");
  expect_error("motion_bad_text.csv", hdc::Status::Format, ":2: column 9: '0.8x' is not a number");
  expect_error("motion_empty.csv", hdc::Status::Format, "no frames");
  expect_error("does_not_exist.csv", hdc::Status::IO, "cannot open");
}

TEST_CASE("motion csv: write then read gives the same clip (xyzw on disk, wxyz in memory)", "[motion]") {
  const hdc::MotionClip c = wave_clip(40, 30.0);
  const std::string path = std::string(HDC_BINARY_DIR) + "/test_motion_roundtrip.csv";
  hdc::write_motion_csv(path, c);
  const hdc::MotionClip r = hdc::read_motion_csv(path, 19);
  REQUIRE(r.num_frames() == 40);
  for (int f = 0; f < 40; ++f) {
    CHECK((r.root_pos[f] - c.root_pos[f]).norm() == 0.0);
    CHECK(r.root_quat[f].coeffs().isApprox(c.root_quat[f].coeffs(), 1e-15));
    CHECK((r.q.col(f) - c.q.col(f)).norm() == 0.0);
  }
  // Column order on disk: x y z qx qy qz qw.
  std::FILE* fp = std::fopen(path.c_str(), "r");
  REQUIRE(fp);
  double v[7];
  REQUIRE(std::fscanf(fp, "%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6]) == 7);
  std::fclose(fp);
  CHECK(v[2] == 0.98);
  CHECK(v[6] == 1.0);  // identity at t = 0: w last
  std::remove(path.c_str());
}

TEST_CASE("reference motion: resampled to 50 Hz with FK bodies and central differences", "[motion]") {
  const hdc::MotionClip c = wave_clip(91, 30.0);  // 3 s
  const hdc::ReferenceMotion m(c, h1(), 0.02);
  REQUIRE(m.num_frames() == 151);
  CHECK(m.duration() == Approx(3.0));
  hdc::Kinematics kin(h1());
  for (int k : {0, 1, 37, 150}) {
    const hdc::MotionSample& s = m.frame(k);
    const double t = 0.02 * k;
    CHECK(s.root_pos.x() == Approx(0.3 * t).margin(1e-12));
    // slerp of a constant-rate yaw is exact
    CHECK(std::abs(s.root_quat.dot(Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * t, Eigen::Vector3d::UnitZ()))))
          == Approx(1.0).margin(1e-12));
    kin.forward(s.root_pos, s.root_quat, s.q);
    Eigen::Matrix3Xd want(3, 23);
    kin.body_positions(hdc::BodySet::Full, want);
    CHECK((s.body_pos - want).norm() < 1e-12);
  }
  // Velocities: central differences; the pelvis moves at 0.3 m/s, yaw rate 0.5 rad/s.
  const hdc::MotionSample& mid = m.frame(75);
  CHECK(mid.body_vel.col(0).x() == Approx(0.3).margin(1e-9));
  CHECK(mid.root_ang_vel.z() == Approx(0.5).margin(1e-9));
  CHECK((mid.body_vel.col(20) - (m.frame(76).body_pos.col(20) - m.frame(74).body_pos.col(20)) / 0.04).norm() < 1e-12);
  // Joint velocity ~ analytic derivative of the (linearly interpolated) wave.
  CHECK(mid.qd[14] == Approx(0.9 * std::cos(3.0 * 1.5)).margin(2e-2));
}

TEST_CASE("reference motion: sample(t) interpolates and clamps without allocating", "[motion]") {
  const hdc::ReferenceMotion m(wave_clip(61, 30.0), h1(), 0.02);
  hdc::MotionSample s = m.make_sample();
  {
    hdc_test::AllocationScope scope;
    m.sample(0.51, s);  // halfway between frames 25 and 26
    CHECK(scope.count() == 0);
  }
  CHECK((s.body_pos - 0.5 * (m.frame(25).body_pos + m.frame(26).body_pos)).norm() < 1e-12);
  m.sample(-1.0, s);
  CHECK((s.body_pos - m.frame(0).body_pos).norm() == 0.0);
  m.sample(100.0, s);
  CHECK((s.body_pos - m.frame(m.num_frames() - 1).body_pos).norm() == 0.0);
}

TEST_CASE("reference motion: load_csv uses the spec's control rate", "[motion]") {
  const std::string path = std::string(HDC_BINARY_DIR) + "/test_motion_load.csv";
  hdc::write_motion_csv(path, wave_clip(31, 30.0));
  const hdc::ReferenceMotion m = hdc::ReferenceMotion::load_csv(path, h1());
  CHECK(m.dt() == 0.02);
  CHECK(m.num_frames() == 51);
  std::remove(path.c_str());
  CHECK_THROWS_AS(hdc::ReferenceMotion(wave_clip(3, 30.0), h1(), 0.0), hdc::Error);
}
