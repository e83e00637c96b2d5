// Issue 27, classes 4 and 6: integers that would wrap and finite but absurd values are refused
// with the field and the allowed range named (hdc/checked.h; robot spec, hdc.config, motion CSV,
// the observation builder's latency).
#include <catch2/catch.hpp>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "hdc/checked.h"
#include "hdc/error.h"
#include "hdc/kinematics.h"
#include "hdc/model_config.h"
#include "hdc/motion.h"
#include "hdc/observation.h"
#include "test_model_util.h"

namespace {

const std::string kH1Dir = std::string(HDC_SOURCE_DIR) + "/robots/h1";

nlohmann::json h1_json() {
  std::ifstream in(kH1Dir + "/h1.json");
  return nlohmann::json::parse(in);
}

std::shared_ptr<const hdc::RobotModel> h1() {
  static const auto model = hdc::RobotModel::load(kH1Dir + "/h1.json");
  return model;
}

// The spec parse's error ("" if none); the JSON text is given so that 64-bit values survive.
std::string spec_error(const std::string& text, hdc::Status* status = nullptr) {
  try {
    (void)hdc::RobotSpec::parse(text, "edited.json", kH1Dir);
    return "";
  } catch (const hdc::Error& e) {
    if (status) *status = e.status();
    return e.what();
  }
}

std::string replace_once(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// A valid 26-column CSV row (the H1's home pose at the origin) with column `col` (1-based) set.
std::string row(int col = 0, const std::string& value = "") {
  std::vector<std::string> v = {"0", "0", "0.98", "0", "0", "0", "1"};
  for (int j = 0; j < 19; ++j) v.push_back("0.1");
  if (col > 0) v[static_cast<std::size_t>(col - 1)] = value;
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? "," : "") + v[i];
  return out + "\n";
}

std::string csv_error(const std::string& text) {
  std::istringstream in(text);
  try {
    (void)hdc::parse_motion_csv(in, "m.csv", 19);
    return "";
  } catch (const hdc::Error& e) {
    return e.what();
  }
}

}  // namespace

TEST_CASE("checked_int: narrows only values inside the range, names the field and the range", "[checked]") {
  CHECK(hdc::checked_int<int>(int64_t{42}, "x") == 42);
  CHECK(hdc::checked_int<int>(uint64_t{7}, "x", 0, 9) == 7);
  CHECK(hdc::checked_int<int32_t>(-5.0, "x") == -5);
  CHECK(hdc::checked_int<uint64_t>(int64_t{0}, "x") == 0u);
  CHECK_THROWS_WITH(hdc::checked_int<int>(int64_t{4294967305}, "spec.n"),
                    Catch::Contains("spec.n = 4294967305 is outside [-2147483648, 2147483647]"));
  CHECK_THROWS_WITH(hdc::checked_int<int>(uint64_t{18446744073709551615u}, "f", 0, 10),
                    Catch::Contains("f = 18446744073709551615 is outside [0, 10]"));
  CHECK_THROWS_WITH(hdc::checked_int<uint64_t>(int64_t{-1}, "seed"), Catch::Contains("seed = -1 is outside [0, "));
  CHECK_THROWS_WITH(hdc::checked_int<int>(1e300, "frames"), Catch::Contains("frames"));
  CHECK_THROWS_AS(hdc::checked_int<int>(std::nan(""), "frames"), hdc::Error);
  CHECK_THROWS_AS(hdc::checked_int<int>(2.5, "frames"), hdc::Error);
  CHECK_THROWS_AS(hdc::checked_int<int>(2147483648.0, "frames"), hdc::Error);
  try {
    (void)hdc::checked_int<int>(int64_t{-3}, "k", 0, 3, hdc::Status::Format);
    FAIL("accepted");
  } catch (const hdc::Error& e) {
    CHECK(e.status() == hdc::Status::Format);
  }
}

TEST_CASE("value ranges: 64-bit integers in the robot spec are refused, not wrapped", "[checked][robot]") {
  const std::string good = h1_json().dump();
  REQUIRE(spec_error(good).empty());
  // "sdk_motor": 0 on the first joint becomes 2^32 + 9 (would wrap to 9).
  const std::string motor0 = "\"sdk_motor\":" + std::to_string(h1_json()["joints"][0]["sdk_motor"].get<int>());
  hdc::Status st = hdc::Status::Ok;
  std::string e = spec_error(replace_once(good, motor0, "\"sdk_motor\":4294967305"), &st);
  CHECK(st == hdc::Status::Format);
  CHECK(contains(e, "edited.json"));
  CHECK(contains(e, ".joints[0].sdk_motor = 4294967305 is outside [0, 19]"));
  e = spec_error(replace_once(good, "\"num_motors\":20", "\"num_motors\":4294967316"));
  CHECK(contains(e, ".sdk.num_motors = 4294967316 is outside [0, 1024]"));
  e = spec_error(replace_once(good, "\"unused_motors\":[9]", "\"unused_motors\":[4294967296]"));
  CHECK(contains(e, ".sdk.unused_motors[0] = 4294967296 is outside [0, 19]"));
  e = spec_error(replace_once(good, "\"unused_motors\":[9]", "\"unused_motors\":[18446744073709551615]"));
  CHECK(contains(e, ".sdk.unused_motors[0] = 18446744073709551615 is outside [0, 19]"));
  e = spec_error(replace_once(good, "\"num_motors\":20", "\"num_motors\":-4294967276"));
  CHECK(contains(e, ".sdk.num_motors = -4294967276 is outside [0, 1024]"));
}

TEST_CASE("value ranges: the robot spec's numbers are bounded and the message gives the range", "[robot]") {
  struct Case {
    const char* what;
    std::function<void(nlohmann::json&)> edit;
    const char* fragment;
  };
  const Case cases[] = {
      {"kp 1e300", [](nlohmann::json& d) { d["joints"][0]["kp"] = 1e300; }, ".joints[0].kp: 1e+300 is outside [-100000, 100000]"},
      {"kd 1e6", [](nlohmann::json& d) { d["joints"][1]["kd"] = 1e6; }, ".joints[1].kd: 1e+06 is outside [-10000, 10000]"},
      {"effort 1e9", [](nlohmann::json& d) { d["joints"][2]["effort"] = 1e9; }, ".joints[2].effort: 1e+09 is outside"},
      {"velocity 1e308", [](nlohmann::json& d) { d["joints"][2]["velocity"] = 1e308; }, ".joints[2].velocity: 1e+308 is outside [-1000, 1000]"},
      {"lower -1e9", [](nlohmann::json& d) { d["joints"][3]["lower"] = -1e9; }, ".joints[3].lower: -1e+09 is outside [-6.28319, 6.28319]"},
      {"upper 100", [](nlohmann::json& d) { d["joints"][3]["upper"] = 100.0; }, ".joints[3].upper: 100 is outside"},
      {"sim_dt 1e-300", [](nlohmann::json& d) { d["sim_dt"] = 1e-300; }, ".sim_dt: 1e-300 is outside [1e-05, 1]"},
      {"control_dt 1e300", [](nlohmann::json& d) { d["control_dt"] = 1e300; }, ".control_dt: 1e+300 is outside [1e-05, 1]"},
      {"home_root_pos 1e308", [](nlohmann::json& d) { d["home_root_pos"][2] = 1e308; }, ".home_root_pos[2]: 1e+308 is outside [-1000, 1000]"},
      {"offset 1e5", [](nlohmann::json& d) { d["extended_bodies"][0]["offset"][0] = 1e5; }, ".extended_bodies[0].offset[0]: 100000 is outside [-10, 10]"},
      {"sole 1e5", [](nlohmann::json& d) { d["feet"]["sole_offset"][1] = -1e5; }, ".feet.sole_offset[1]: -100000 is outside [-10, 10]"},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    nlohmann::json d = h1_json();
    c.edit(d);
    hdc::Status st = hdc::Status::Ok;
    const std::string e = spec_error(d.dump(), &st);
    INFO(e);
    CHECK(st == hdc::Status::Format);
    CHECK(contains(e, c.fragment));
  }
  // Negative gains and limits keep their own message (the range is symmetric on purpose).
  nlohmann::json d = h1_json();
  d["joints"][0]["kp"] = -1.0;
  CHECK(contains(spec_error(d.dump()), "kp and kd must be >= 0"));
}

TEST_CASE("value ranges: hdc.config integers beyond int are refused, not wrapped", "[checked][model]") {
  const std::string good = hdc::to_json(hdc_test::small_config());
  REQUIRE_NOTHROW(hdc::parse_hdc_config(good));
  for (const char* v : {"4294967305", "18446744073709551615", "-4294967287"}) {
    INFO(v);
    try {
      (void)hdc::parse_hdc_config(replace_once(good, "\"ffn_dim\":24", std::string("\"ffn_dim\":") + v));
      FAIL("accepted");
    } catch (const hdc::Error& e) {
      CHECK(e.status() == hdc::Status::Format);
      CHECK_THAT(e.what(), Catch::Contains(std::string("model.ffn_dim = ") + v + " is outside [-2147483648, 2147483647]"));
    }
  }
}

TEST_CASE("value ranges: a motion CSV with absurd finite values names file, line, column and range", "[motion]") {
  REQUIRE(csv_error(row() + row()).empty());
  // 1e308 at frame 0 (root x), mid-motion (line 3, root z), a joint, a quaternion component.
  std::string e = csv_error(row(1, "1e308") + row());
  CHECK(contains(e, "m.csv:1: column 1: root position [m] 1e308 is outside [-1000, 1000]"));
  e = csv_error(row() + row() + row(3, "1e308") + row());
  CHECK(contains(e, "m.csv:3: column 3: root position [m] 1e308 is outside [-1000, 1000]"));
  e = csv_error(row() + row(9, "-1e300"));
  CHECK(contains(e, "m.csv:2: column 9: joint angle [rad] -1e300 is outside [-6.28319, 6.28319]"));
  e = csv_error(row() + row(26, "7"));
  CHECK(contains(e, "m.csv:2: column 26: joint angle [rad] 7 is outside"));
  e = csv_error(row(5, "1e308"));  // the quaternion is bounded by its unit norm
  CHECK(contains(e, "m.csv:1: column 4: quaternion norm inf is not 1"));
  CHECK(contains(csv_error(row(1, "-1000.5")), "column 1"));
  // The bounds themselves are inside.
  CHECK(csv_error(row(1, "1000") + row(2, "-1000") + row(8, "6.28") + row(26, "-6.28")).empty());
  // fps outside [1, 10000].
  std::istringstream in(row() + row());
  CHECK_THROWS_WITH(hdc::parse_motion_csv(in, "m.csv", 19, 1e-300), Catch::Contains("fps must be in [1, 10000]"));
}

TEST_CASE("value ranges: a clip built in code is range-checked and its velocities stay finite", "[motion]") {
  hdc::MotionClip clip;
  clip.fps = 30;
  for (int f = 0; f < 10; ++f) {
    clip.root_pos.emplace_back(0.01 * f, 0, 0.98);
    clip.root_quat.push_back(Eigen::Quaterniond::Identity());
  }
  clip.q = Eigen::MatrixXd::Constant(19, 10, 0.1);
  hdc::MotionClip bad = clip;
  bad.root_pos[5].x() = 1e308;
  CHECK_THROWS_WITH(hdc::ReferenceMotion(bad, h1(), 0.02), Catch::Contains("motion frame 5: root position [m] 1e+308 is outside"));
  bad = clip;
  bad.q(4, 0) = -1e300;
  CHECK_THROWS_WITH(hdc::ReferenceMotion(bad, h1(), 0.02), Catch::Contains("motion frame 0: joint angle [rad]"));
  bad = clip;
  bad.fps = 1e-300;  // a duration of 3e300 s: no int frame count
  CHECK_THROWS_WITH(hdc::ReferenceMotion(bad, h1(), 0.02), Catch::Contains("duration"));
  // The extremes of the ranges from one frame to the next: every derived velocity finite.
  hdc::MotionClip wild = clip;
  for (int f = 0; f < 10; ++f) {
    wild.root_pos[static_cast<std::size_t>(f)] = Eigen::Vector3d::Constant(f % 2 ? 1e3 : -1e3);
    wild.q.col(f).setConstant(f % 2 ? hdc::kMaxMotionJoint : -hdc::kMaxMotionJoint);
  }
  const hdc::ReferenceMotion m(wild, h1(), 0.02);
  for (int k = 0; k < m.num_frames(); ++k) {
    const hdc::MotionSample& s = m.frame(k);
    REQUIRE(s.body_vel.allFinite());
    REQUIRE(s.qd.allFinite());
    REQUIRE(s.root_lin_vel.allFinite());
    REQUIRE(s.root_ang_vel.allFinite());
  }
}

TEST_CASE("value ranges: the observation latency is refused outside [0, 1] s, later builds keep working",
          "[observation]") {
  hdc::ObservationBuilder lat(h1(), hdc::BodySet::ThreePoint, {true, false});
  for (const double v : {1.0 + 1e-9, 1e300, static_cast<double>(FLT_MAX) * 2, -1e-300, std::nan(""),
                         std::numeric_limits<double>::infinity()}) {
    INFO(v);
    CHECK(lat.set_latency(v) == hdc::Status::InvalidArgument);
  }
  CHECK(lat.latency() == 0.0);
  CHECK(lat.set_latency(1.0) == hdc::Status::Ok);
  CHECK(lat.set_latency(0.0) == hdc::Status::Ok);
}
