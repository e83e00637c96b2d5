#include "controller_policy.h"

#include <cmath>
#include <filesystem>

namespace hdc::sim {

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

Status ControllerPolicy::observe(const RobotState& state, double t) {
  ref().sample(aim_time(t), sample_);  // the reference when the action acts
  const Status st = builder_.build(state, sample_, obs_.data());
  if (st != Status::Ok) return st;
  if (noise_.level() > 0) noise_.apply(obs_.data(), sim().obs_noise_rng());
  return Status::Ok;
}

Status ControllerPolicy::reset(const RobotState& state) {
  if (!bound()) return Status::State;
  if (builder_.has_latency_term()) {
    const Status ls = builder_.set_latency(told_latency_s_ >= 0 ? told_latency_s_ : sim().dr().latency_s);
    if (ls != Status::Ok) return ls;
  }
  if (builder_.has_prev_action_term()) {
    const Status ps = builder_.set_prev_action(state.q);  // what the PD holds at reset
    if (ps != Status::Ok) return ps;
  }
  const Status st = observe(state, 0.0);
  return st == Status::Ok ? controller_.reset(obs_.data()) : st;
}

Status ControllerPolicy::act(const RobotState& state, double t, Eigen::Ref<Eigen::VectorXd> targets) {
  if (!bound()) return Status::State;
  Status st = observe(state, t);
  if (st != Status::Ok) return st;
  st = controller_.step(obs_.data(), action_.data());
  if (st != Status::Ok) return st;
  if (builder_.has_prev_action_term()) builder_.set_prev_action(action_.data());  // finite: step() was Ok
  for (Eigen::Index j = 0; j < targets.size(); ++j) targets[j] = action_[static_cast<size_t>(j)];
  return Status::Ok;
}

}  // namespace hdc::sim
