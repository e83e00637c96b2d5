// Robot spec robots/h1/h1.json and its checks against the URDF.
#include <catch2/catch.hpp>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "hdc/error.h"
#include "hdc/kinematics.h"

namespace {

const std::string kDir = std::string(HDC_SOURCE_DIR) + "/robots/h1";

nlohmann::json h1_json() {
  std::ifstream in(kDir + "/h1.json");
  return nlohmann::json::parse(in);
}

// Builds a model from an edited copy of h1.json; returns the error message ("" if none).
std::string model_error(const nlohmann::json& doc, hdc::Status* status = nullptr) {
  try {
    hdc::RobotModel m(hdc::RobotSpec::parse(doc.dump(), "edited.json", kDir));
    return "";
  } catch (const hdc::Error& e) {
    if (status) *status = e.status();
    return e.what();
  }
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("robot spec: h1.json holds the facts' joints, gains, home pose and SDK map", "[robot]") {
  const hdc::RobotSpec s = hdc::RobotSpec::load(kDir + "/h1.json");
  REQUIRE(s.num_joints() == 19);
  CHECK(s.joints[0].name == "left_hip_yaw_joint");
  CHECK(s.joints[10].name == "torso_joint");
  CHECK(s.joints[18].name == "right_elbow_joint");
  CHECK(s.imu_body == "torso_link");
  CHECK(s.root_body == "pelvis");
  CHECK(s.urdf_path == kDir + "/h1.urdf");
  // OmniH2O gains (docs/robot.md "Gains (OmniH2O)")
  const std::vector<double> kp = {200, 200, 200, 300, 40, 200, 200, 200, 300, 40, 300,
                                  100, 100, 100, 100, 100, 100, 100, 100};
  const std::vector<double> kd = {5, 5, 5, 6, 2, 5, 5, 5, 6, 2, 6, 2, 2, 2, 2, 2, 2, 2, 2};
  const std::vector<int> motor = {7, 3, 4, 5, 10, 8, 0, 1, 2, 11, 6, 16, 17, 18, 19, 12, 13, 14, 15};
  for (int j = 0; j < 19; ++j) {
    CHECK(s.kp()[j] == kp[static_cast<std::size_t>(j)]);
    CHECK(s.kd()[j] == kd[static_cast<std::size_t>(j)]);
    CHECK(s.joints[static_cast<std::size_t>(j)].sdk_motor == motor[static_cast<std::size_t>(j)]);
    CHECK(s.joints[static_cast<std::size_t>(j)].weak_motor == (motor[static_cast<std::size_t>(j)] >= 10));
  }
  CHECK(s.sdk_num_motors == 20);
  CHECK(s.sdk_unused_motors == std::vector<int>{9});
  Eigen::VectorXd home = Eigen::VectorXd::Zero(19);
  home << 0, 0, -0.4, 0.8, -0.4, 0, 0, -0.4, 0.8, -0.4, 0, 0, 0, 0, 0, 0, 0, 0, 0;
  CHECK(s.home_q() == home);
  CHECK(s.home_root_pos.z() == 0.98);
  CHECK(s.joints[2].lower == -1.57);
  CHECK(s.joints[13].effort == 18);
  CHECK(s.three_point == std::vector<std::string>{"left_hand", "right_hand", "head"});
  CHECK(s.full.size() == 23);
}

TEST_CASE("robot spec: bad files and fields are named", "[robot]") {
  CHECK_THROWS_WITH(hdc::RobotSpec::load("/nonexistent/h1.json"), Catch::Contains("/nonexistent/h1.json: cannot open"));
  CHECK_THROWS_WITH(hdc::RobotSpec::parse("{", "x.json", kDir), Catch::Contains("x.json: not valid JSON"));
  auto doc = h1_json();
  doc["joints"][3].erase("kp");
  CHECK(contains(model_error(doc), "edited.json: .joints[3].kp: missing"));
  doc = h1_json();
  doc["joints"][4]["home"] = 2.0;
  CHECK(contains(model_error(doc), ".joints[4].home: outside [lower, upper]"));
  doc = h1_json();
  doc["joints"][5]["sdk_motor"] = 7;
  CHECK(contains(model_error(doc), ".joints[5].sdk_motor: motor used twice"));
  doc = h1_json();
  doc["joints"][5]["sdk_motor"] = 9;
  CHECK(contains(model_error(doc), ".joints[5].sdk_motor: motor 9 is listed in sdk.unused_motors"));
  doc = h1_json();
  doc["body_sets"]["3point"][1] = "left_hand";
  CHECK(contains(model_error(doc), ".body_sets.3point[1]: duplicate name 'left_hand'"));
}

TEST_CASE("robot spec: the feet section", "[robot]") {
  const hdc::RobotSpec s = hdc::RobotSpec::load(kDir + "/h1.json");
  REQUIRE(s.has_feet);
  CHECK(s.feet.left == "left_ankle_link");
  CHECK(s.feet.right == "right_ankle_link");
  CHECK(s.feet.sole_offset == Eigen::Vector3d(0.05, 0.0, -0.07));
  // Optional: a spec without it loads (the oracle and the motion generator refuse it).
  auto doc = h1_json();
  doc.erase("feet");
  CHECK(model_error(doc) == "");
  CHECK_FALSE(hdc::RobotSpec::parse(doc.dump(), "edited.json", kDir).has_feet);
  // Refusals name the field.
  doc = h1_json();
  doc["feet"] = "left_ankle_link";
  CHECK(contains(model_error(doc), "edited.json: .feet: expected an object"));
  doc = h1_json();
  doc["feet"].erase("right");
  CHECK(contains(model_error(doc), "edited.json: .feet.right: missing"));
  doc = h1_json();
  doc["feet"]["left"] = "";
  CHECK(contains(model_error(doc), ".feet.left: expected a non-empty string"));
  doc = h1_json();
  doc["feet"]["right"] = "left_ankle_link";
  CHECK(contains(model_error(doc), ".feet.right: the same link as feet.left"));
  doc = h1_json();
  doc["feet"].erase("sole_offset");
  CHECK(contains(model_error(doc), ".feet.sole_offset: missing"));
  doc = h1_json();
  doc["feet"]["sole_offset"] = {0.05, -0.07};
  CHECK(contains(model_error(doc), ".feet.sole_offset: expected an array of 3 numbers"));
  doc = h1_json();
  doc["feet"]["sole_offset"][2] = "low";
  CHECK(contains(model_error(doc), ".feet.sole_offset[2]: expected a finite number"));
  // Against the URDF: real links only (an extended body is not a foot).
  doc = h1_json();
  doc["feet"]["left"] = "left_foot_link";
  hdc::Status st = hdc::Status::Ok;
  CHECK(contains(model_error(doc, &st), "edited.json: feet.left 'left_foot_link' is not a URDF link"));
  CHECK(st == hdc::Status::Format);
  doc = h1_json();
  doc["feet"]["right"] = "right_hand";
  CHECK(contains(model_error(doc), "feet.right 'right_hand' is not a URDF link"));
}

TEST_CASE("robot model: spec and URDF must agree", "[robot]") {
  auto doc = h1_json();
  hdc::Status st = hdc::Status::Ok;
  CHECK(model_error(doc) == "");
  doc["joints"][2]["lower"] = -3.14;  // the newer, wide hip-pitch range: not what our URDF says
  CHECK(contains(model_error(doc, &st), "h1.urdf: joint 'left_hip_pitch_joint': lower -1.57 differs from edited.json (-3.14)"));
  CHECK(st == hdc::Status::Format);
  doc = h1_json();
  doc["joints"][7]["name"] = "right_hip_pitch";
  CHECK(contains(model_error(doc), "movable joint 'right_hip_pitch_joint' is not in edited.json"));
  doc = h1_json();
  doc["body_sets"]["full"][4] = "left_foot";
  CHECK(contains(model_error(doc), "body_sets.full: 'left_foot' is neither a URDF link nor an extended body"));
  doc = h1_json();
  doc["extended_bodies"][0]["parent"] = "left_wrist";
  CHECK(contains(model_error(doc), "extended body 'left_hand': parent 'left_wrist' is not a URDF link"));
  doc = h1_json();
  doc["imu_body"] = "imu";
  CHECK(contains(model_error(doc), "imu_body 'imu' is not a URDF link"));
  doc = h1_json();
  doc["urdf"] = "missing.urdf";
  CHECK(contains(model_error(doc, &st), "missing.urdf: cannot open URDF"));
  CHECK(st == hdc::Status::IO);
  doc = h1_json();
  doc["urdf"] = "h1.json";  // not XML
  CHECK(contains(model_error(doc), "h1.json: not a valid URDF"));
}

TEST_CASE("robot spec: duplicate keys and deep nesting are refused by the JSON intake", "[robot][json]") {
  auto doc = h1_json();
  doc["joints"][3]["kp"] = 12345.5;  // a unique value to find in the text
  std::string text = doc.dump();
  const std::string kp = "\"kp\":12345.5";
  const std::size_t at = text.find(kp);
  REQUIRE(at != std::string::npos);
  text.insert(at + kp.size(), ",\"kp\":1.0");  // the last value used to win silently
  try {
    (void)hdc::RobotSpec::parse(text, "edited.json", kDir);
    FAIL("accepted a duplicate key");
  } catch (const hdc::Error& e) {
    CHECK(e.status() == hdc::Status::Format);
    CHECK(std::string(e.what()) ==
          "edited.json: duplicate key \"kp\" in \"joints[3]\" at byte " + std::to_string(at + kp.size() + 1));
  }
  CHECK_THROWS_WITH(hdc::RobotSpec::parse("{\"robot\": \"h1\", \"robot\": \"h2\"}", "x.json", kDir),
                    Catch::Contains("x.json: duplicate key \"robot\" in the top-level object at byte 16"));
  // 200 KB of '[': a stack overflow before the intake; now a Format error, from text and from a file.
  const std::string deep = "{\"robot\": " + std::string(200000, '[') + std::string(200000, ']') + "}";
  CHECK_THROWS_WITH(hdc::RobotSpec::parse(deep, "deep.json", kDir),
                    Catch::Contains("deep.json: nesting deeper than 64 levels (the limit) at byte 73 in \"robot[0]"));
  const std::string path = "/tmp/hdc_test_robot_deep_" + std::to_string(reinterpret_cast<std::uintptr_t>(&doc)) + ".json";
  {
    std::ofstream f(path);
    f << deep;
  }
  CHECK_THROWS_WITH(hdc::RobotSpec::load(path), Catch::Contains(path + ": nesting deeper than 64 levels"));
  std::remove(path.c_str());
}
