// compat.cpp — see hdc/compat.h.
#include "hdc/compat.h"

#include <cmath>
#include <vector>

#include <nlohmann/json.hpp>

#include "hdc/error.h"
#include "hdc/observation.h"
#include "json_dom.h"

namespace hdc {

ModelObservation check_model_observation(const Model& model, const std::string& source, const RobotSpec& spec) {
  const HdcConfig& c = model.config();
  const auto fail = [&](const std::string& what) {
    throw Error(Status::Format, "weights '" + source + "': hdc.config " + what);
  };
  if (c.robot.empty()) fail("has no \"robot\" (needed to run it on a robot)");
  if (c.robot != spec.robot) fail("\"robot\" is '" + c.robot + "', the robot spec is '" + spec.robot + "'");
  if (!(std::abs(c.control_hz * spec.control_dt - 1.0) < 1e-6))
    fail("\"control_hz\" is " + std::to_string(c.control_hz) + ", the robot runs at " + std::to_string(1.0 / spec.control_dt) + " Hz");
  if (c.observation_json.empty()) fail("has no \"observation\" section");
  nlohmann::json o;
  try {
    o = parse_json(c.observation_json, "hdc.config observation");  // the JSON intake (json_dom.h)
  } catch (const std::exception& e) {
    fail(std::string("\"observation\" is not JSON: ") + e.what());
  }
  const auto str_list = [&](const char* key) {
    if (!o.contains(key) || !o[key].is_array()) fail(std::string("\"observation.") + key + "\" is missing or not a list");
    std::vector<std::string> v;
    for (const auto& e : o[key]) {
      if (!e.is_string()) fail(std::string("\"observation.") + key + "\" holds a non-string");
      v.push_back(e.get<std::string>());
    }
    return v;
  };
  if (!o.contains("goal") || !o["goal"].is_string()) fail("\"observation.goal\" is missing");
  const std::string goal = o["goal"].get<std::string>();
  if (goal != "3point" && goal != "full") fail("\"observation.goal\" is '" + goal + "' (expected 3point or full)");
  const BodySet set = goal == "3point" ? BodySet::ThreePoint : BodySet::Full;
  const auto joints = str_list("joints");
  if (static_cast<int>(joints.size()) != spec.num_joints()) fail("\"observation.joints\" has " + std::to_string(joints.size()) + " names, the robot " + std::to_string(spec.num_joints()));
  for (int j = 0; j < spec.num_joints(); ++j)
    if (joints[static_cast<size_t>(j)] != spec.joints[static_cast<size_t>(j)].name)
      fail("\"observation.joints\"[" + std::to_string(j) + "] is '" + joints[static_cast<size_t>(j)] + "', the robot's is '" + spec.joints[static_cast<size_t>(j)].name + "'");
  if (str_list("bodies") != spec.bodies(set)) fail("\"observation.bodies\" differ from the robot's " + goal + " body set");
  if (!o.contains("imu_body") || o["imu_body"] != spec.imu_body) fail("\"observation.imu_body\" is not '" + spec.imu_body + "'");
  const ObservationTerms terms = c.observation_terms;  // parse_hdc_config checked the flags
  const ObservationLayout l = ObservationLayout::make(spec.num_joints(), static_cast<int>(spec.bodies(set).size()), terms);
  if (model.model_config().obs_dim != l.dim)
    fail("model.obs_dim is " + std::to_string(model.model_config().obs_dim) + ", the " + goal + " observation" +
         (terms.latency ? " with the latency term" : "") + (terms.prev_action ? " with the prev_action term" : "") +
         " has " + std::to_string(l.dim));
  if (model.model_config().action_dim != spec.num_joints())
    fail("model.action_dim is " + std::to_string(model.model_config().action_dim) + ", the robot has " + std::to_string(spec.num_joints()) + " joints");
  return {set, terms};
}

}  // namespace hdc
