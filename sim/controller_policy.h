// controller_policy.h — an HDC weights file as a simulator policy: hdc::Controller (the
// streaming DiT) fed by hdc::ObservationBuilder, exactly as a deployment runs it, plus the
// paper's observation noise in the dr_noise setting (hdc::ObservationNoise).
//
// From bind(): the reference (its goals, sampled at the next control tick), the episode's true
// control latency (Sim::dr(), for a latency-term model unless told one) and the sim's
// observation-noise stream. The observation is built from the RobotState that act() gets.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hdc/compat.h"
#include "hdc/controller.h"
#include "hdc/kinematics.h"
#include "hdc/model.h"
#include "obs_noise.h"
#include "hdc/observation.h"
#include "policy.h"

namespace hdc::sim {

// The model↔robot check of the core (hdc/compat.h) decides the goal set and terms:
// hdc::check_model_observation, hdc::ModelObservation.

// How a ControllerPolicy runs its model; the defaults are the clean setting.
struct ControllerPolicyOptions {
  double obs_noise_level = 0.0;  // > 0: the paper's observation noise at that level (dr_noise)
  ObservationNoiseScales noise_scales;  // its per-term scales (default: the paper's)
  uint64_t seed = 0;  // the controller's noise seed
  // A model with the latency term is told this latency, or (< 0) each episode's true control
  // latency (the Sim's DrSample, as the oracle is told).
  double told_latency_s = -1.0;
  std::optional<Sampling> sampling;  // overrides the model's inference.sampling when set
};

class ControllerPolicy final : public SimPolicy {
 public:
  // Loads the weights (throws hdc::Error naming the file), checks them against the robot and
  // sizes the observation. A model with the previous-action term sees its own last output (q at
  // reset).
  ControllerPolicy(const std::string& weights_path, std::shared_ptr<const RobotModel> robot,
                   const ReferenceMotion& shape_of, const ControllerPolicyOptions& options = {});
  // The same from a loaded model (immutable: one per process, shared by the threads' policies);
  // `source` names it in errors.
  ControllerPolicy(std::shared_ptr<const Model> model, const std::string& source, std::shared_ptr<const RobotModel> robot,
                   const ReferenceMotion& shape_of, const ControllerPolicyOptions& options = {});
  std::string name() const override { return name_; }
  Status reset(const RobotState& state) override;
  Status act(const RobotState& state, double t, Eigen::Ref<Eigen::VectorXd> targets) override;
  uint64_t denoiser_calls() const noexcept override { return controller_.denoiser_calls(); }

  const Controller& controller() const noexcept { return controller_; }
  const ObservationBuilder& observation_builder() const noexcept { return builder_; }
  const std::vector<float>& last_observation() const noexcept { return obs_; }

 private:
  static ControllerParams controller_params(const ControllerPolicyOptions& options);
  Status observe(const RobotState& state, double t);

  std::string name_;
  std::shared_ptr<const Model> model_;
  ModelObservation terms_;  // before builder_: it is built from it
  ObservationBuilder builder_;
  Controller controller_;
  ObservationNoise noise_;
  MotionSample sample_;
  std::vector<float> obs_, action_;
  double told_latency_s_;
};

}  // namespace hdc::sim
