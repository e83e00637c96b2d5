#include "controller_policy.h"

#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

namespace hdc::sim {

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
    o = nlohmann::json::parse(c.observation_json);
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

ControllerPolicy::ControllerPolicy(const std::string& weights_path, std::shared_ptr<const RobotModel> robot,
                                   const ReferenceMotion& shape_of, const ControllerPolicyOptions& options)
    : ControllerPolicy(Model::load(weights_path), weights_path, std::move(robot), shape_of, options) {}

ControllerPolicy::ControllerPolicy(std::shared_ptr<const Model> model, const std::string& source,
                                   std::shared_ptr<const RobotModel> robot, const ReferenceMotion& shape_of,
                                   const ControllerPolicyOptions& options)
    : name_(std::filesystem::path(source).filename().string()),
      model_(std::move(model)),
      terms_(check_model_observation(*model_, source, robot->spec())),
      builder_(robot, terms_.goal, terms_.terms),
      controller_(model_, controller_params(options)),
      noise_(builder_.layout(), options.noise_scales, options.obs_noise_level),
      sample_(shape_of.make_sample()),
      obs_(static_cast<size_t>(builder_.dim())),
      action_(static_cast<size_t>(model_->model_config().action_dim)),
      told_latency_s_(options.told_latency_s) {
  if (!std::isfinite(told_latency_s_))
    throw Error(Status::InvalidArgument, "ControllerPolicy: the told latency must be finite (< 0: the true one)");
}

ControllerParams ControllerPolicy::controller_params(const ControllerPolicyOptions& options) {
  ControllerParams p;
  p.seed = options.seed;
  p.sampling = options.sampling;
  return p;
}

Status ControllerPolicy::observe(Sim& sim, const ReferenceMotion& ref, int tick) {
  ref.sample((tick + 1) * sim.control_dt(), sample_);  // the reference when the action acts
  const Status st = builder_.build(sim.state(), sample_, obs_.data());
  if (st != Status::Ok) return st;
  if (noise_.level() > 0) noise_.apply(obs_.data(), sim.obs_noise_rng());
  return Status::Ok;
}

Status ControllerPolicy::reset(Sim& sim, const ReferenceMotion& ref) {
  if (builder_.has_latency_term()) {
    const Status ls = builder_.set_latency(told_latency_s_ >= 0 ? told_latency_s_ : sim.dr().latency_s);
    if (ls != Status::Ok) return ls;
  }
  if (builder_.has_prev_action_term()) {
    const Status ps = builder_.set_prev_action(sim.state().q);  // what the PD holds at reset
    if (ps != Status::Ok) return ps;
  }
  const Status st = observe(sim, ref, 0);
  return st == Status::Ok ? controller_.reset(obs_.data()) : st;
}

Status ControllerPolicy::act(Sim& sim, const ReferenceMotion& ref, int tick, Eigen::Ref<Eigen::VectorXd> targets) {
  Status st = observe(sim, ref, tick);
  if (st != Status::Ok) return st;
  st = controller_.step(obs_.data(), action_.data());
  if (st != Status::Ok) return st;
  if (builder_.has_prev_action_term()) builder_.set_prev_action(action_.data());  // finite: step() was Ok
  for (Eigen::Index j = 0; j < targets.size(); ++j) targets[j] = action_[static_cast<size_t>(j)];
  return Status::Ok;
}

}  // namespace hdc::sim
