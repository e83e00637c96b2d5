// The one model↔robot compatibility check (hdc/compat.h): the shipped and test models fit the
// H1, and each mismatch is refused with the file and the first field that does not fit.
#include <catch2/catch.hpp>

#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "hdc/compat.h"
#include "hdc/error.h"
#include "hdc/kinematics.h"
#include "hdc/safetensors.h"

namespace {

const hdc::RobotSpec& h1() {
  static const auto m = hdc::RobotModel::load(HDC_SOURCE_DIR "/robots/h1/h1.json");
  return m->spec();
}

// The test model h1_tiny_3point with its hdc.config edited by `edit`.
std::shared_ptr<const hdc::Model> edited(const std::function<void(nlohmann::json&)>& edit) {
  hdc::SafetensorsFile f = hdc::read_safetensors(HDC_TEST_DATA_DIR "/h1_tiny_3point.safetensors");
  nlohmann::json c = nlohmann::json::parse(f.metadata.at("hdc.config"));
  edit(c);
  f.metadata["hdc.config"] = c.dump();
  return hdc::Model::from_file(f, "edited.safetensors");
}

void refused(const std::function<void(nlohmann::json&)>& edit, const std::string& field) {
  INFO("expected a refusal naming " << field);
  const auto m = edited(edit);
  try {
    (void)hdc::check_model_observation(*m, "edited.safetensors", h1());
    FAIL("not refused");
  } catch (const hdc::Error& e) {
    CHECK(e.status() == hdc::Status::Format);
    CHECK_THAT(e.what(), Catch::Contains("edited.safetensors") && Catch::Contains(field));
  }
}

}  // namespace

TEST_CASE("compat: the test and shipped models fit the H1", "[compat]") {
  const auto three = hdc::Model::load(HDC_TEST_DATA_DIR "/h1_tiny_3point.safetensors");
  const hdc::ModelObservation a = hdc::check_model_observation(*three, "h1_tiny_3point", h1());
  CHECK(a.goal == hdc::BodySet::ThreePoint);
  CHECK_FALSE(a.terms.latency);
  CHECK_FALSE(a.terms.prev_action);
  const auto full = hdc::Model::load(HDC_TEST_DATA_DIR "/h1_tiny_full_terms.safetensors");
  const hdc::ModelObservation b = hdc::check_model_observation(*full, "h1_tiny_full_terms", h1());
  CHECK(b.goal == hdc::BodySet::Full);
  CHECK(b.terms.latency);
  CHECK(b.terms.prev_action);
  for (const char* w : {"h1-3point", "h1-full"}) {
    INFO(w);
    const auto m = hdc::Model::load(std::string(HDC_SOURCE_DIR "/weights/") + w + ".safetensors");
    CHECK_NOTHROW(hdc::check_model_observation(*m, w, h1()));
  }
  CHECK_NOTHROW(hdc::check_model_observation(*edited([](nlohmann::json&) {}), "edited.safetensors", h1()));
}

TEST_CASE("compat: a model that does not fit the robot is refused by file and field", "[compat]") {
  refused([](nlohmann::json& c) { c.erase("robot"); }, "\"robot\"");
  refused([](nlohmann::json& c) { c["robot"] = "unitree_g1"; }, "unitree_g1");
  refused([](nlohmann::json& c) { c["control_hz"] = 100; }, "\"control_hz\"");
  refused([](nlohmann::json& c) { c.erase("observation"); }, "\"observation\"");
  refused([](nlohmann::json& c) { c["observation"].erase("goal"); }, "observation.goal");
  refused([](nlohmann::json& c) { c["observation"]["goal"] = "hands"; }, "observation.goal");
  refused([](nlohmann::json& c) { c["observation"]["joints"][3] = "left_knee"; }, "observation.joints\"[3]");
  refused([](nlohmann::json& c) { c["observation"]["joints"].erase(18); }, "observation.joints");
  refused([](nlohmann::json& c) { c["observation"].erase("joints"); }, "observation.joints");
  refused([](nlohmann::json& c) { c["observation"]["bodies"][0] = "left_wrist"; }, "observation.bodies");
  refused([](nlohmann::json& c) { c["observation"]["goal"] = "full"; }, "observation.bodies");
  refused([](nlohmann::json& c) { c["observation"]["imu_body"] = "pelvis"; }, "observation.imu_body");
  refused([](nlohmann::json& c) { c["observation"].erase("imu_body"); }, "observation.imu_body");
  // The optional terms count in obs_dim: a model that claims one it was not sized for.
  refused([](nlohmann::json& c) { c["observation"]["latency"] = true; }, "model.obs_dim");
}
