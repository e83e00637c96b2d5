// The HDC controller behind the core's Policy interface, for the H1 adapter (hdc_policy.h).
#include "hdc_policy.h"

#include <filesystem>
#include <string>

#include "hdc/compat.h"
#include "hdc/error.h"

namespace hdc::h1 {

HdcPolicy::HdcPolicy(std::shared_ptr<const Model> model, const std::string& source,
                     std::shared_ptr<const RobotModel> robot, ReferenceMotion motion, const ControllerParams& params,
                     double latency_s)
    : name_(std::filesystem::path(source).filename().string()),
      fit_(check_model_observation(*model, source, robot->spec())),
      controller_(model, params),
      motion_(std::move(motion)),
      builder_(robot, fit_.goal, fit_.terms),
      ref_(motion_.make_sample()),
      obs_(static_cast<size_t>(builder_.dim())),
      action_(static_cast<size_t>(controller_.action_dim())),
      dt_(motion_.dt()) {
  if (builder_.has_latency_term()) {
    if (latency_s < 0)
      throw Error(Status::InvalidArgument, "hdc policy: " + name_ + " observes the control latency: give the robot's "
                                           "measured control latency (hdc-h1-deploy --latency-ms MS)");
    if (builder_.set_latency(latency_s) != Status::Ok)
      throw Error(Status::InvalidArgument, "hdc policy: control latency " + std::to_string(latency_s) +
                                           " s is outside [0, 1] s");
  }
}

bool HdcPolicy::observe(const RobotState& state, double t) noexcept {
  motion_.sample(t + dt_, ref_);  // the reference at the time the action will act
  last_ = builder_.build(state, ref_, obs_.data());
  return last_ == Status::Ok;
}

Status HdcPolicy::reset(const RobotState& state) {
  if (builder_.has_prev_action_term() && (last_ = builder_.set_prev_action(state.q)) != Status::Ok) return last_;
  if (!observe(state, 0.0)) return last_;
  last_ = controller_.reset(obs_.data());
  return last_;
}

Status HdcPolicy::act(const RobotState& state, double t, Eigen::Ref<Eigen::VectorXd> target) {
  if (target.size() != controller_.action_dim()) return last_ = Status::Shape;
  if (!observe(state, t)) return last_;
  last_ = controller_.step(obs_.data(), action_.data());
  if (last_ != Status::Ok) return last_;
  if (builder_.has_prev_action_term()) builder_.set_prev_action(action_.data());
  for (int j = 0; j < controller_.action_dim(); ++j) target[j] = action_[static_cast<size_t>(j)];
  return Status::Ok;
}

}  // namespace hdc::h1
