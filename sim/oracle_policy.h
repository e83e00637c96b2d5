// oracle_policy.h — the privileged oracle (oracle.h) as a Policy for hdc-track / hdc-eval /
// hdc-collect ("--policy oracle").
//
// Privileged inputs, through bind(): the full MuJoCo state of the sim, its clock (the reference
// is sampled at Sim::time() + lookahead; the RobotState and t of act() are not read) and the
// episode's control latency (Sim::dr().latency_steps), so that the oracle's predictor matches
// the sim's latency queue.
// At reset() the raw reference is conditioned (reference_conditioner.h: feet planted, limits,
// balance, a blend from the start state) unless config.condition_reference is off; that
// allocates. act() samples the conditioned reference; the goal and the metrics stay the raw one.
// Everything else it is not told (masses, COM offset, kp/kd scales, friction, torque noise):
// its disturbance observer absorbs those. It still acts only through the joint targets.
#pragma once

#include <memory>
#include <string>

#include "oracle.h"
#include "policy.h"

namespace hdc::sim {

// The oracle configuration for a robot: the joint names, nominal kp/kd, root body, feet and home
// pose of its RobotConfig (which come from the robot spec), the default tuning and the sim's
// decimation. Throws hdc::Error(InvalidArgument) naming the spec's "feet" when the robot has none.
OracleConfig oracle_config_for(const RobotConfig& robot);
inline OracleConfig oracle_config_for(const SimModel& sim_model) { return oracle_config_for(sim_model.robot()); }

class OraclePolicy final : public SimPolicy {
 public:
  // Builds the oracle on the sim's nominal model (linearization + Riccati, ~0.1–0.5 s).
  OraclePolicy(std::shared_ptr<const SimModel> sim_model, const ReferenceMotion& shape_of,
               const OracleConfig& config);
  OraclePolicy(std::shared_ptr<const SimModel> sim_model, const ReferenceMotion& shape_of)
      : OraclePolicy(sim_model, shape_of, oracle_config_for(*sim_model)) {}

  std::string name() const override { return oracle_.config().sensing ? "sensing_oracle" : "oracle"; }
  void bind(Sim& sim, const ReferenceMotion& ref) override {
    SimPolicy::bind(sim, ref);
    tracked_ = nullptr;  // conditioned again at reset()
  }
  Status reset(const RobotState& state) override;
  Status act(const RobotState& state, double t, Eigen::Ref<Eigen::VectorXd> targets) override;

  const Oracle& oracle() const noexcept { return oracle_; }
  // What the conditioner made of the episode's reference at reset().
  const ConditionerReport& conditioner_report() const noexcept { return conditioner_.report(); }

 private:
  std::shared_ptr<const SimModel> sim_model_;
  Oracle oracle_;
  ReferenceConditioner conditioner_;
  const ReferenceMotion* tracked_ = nullptr;  // the conditioned reference (or the raw one)
  MotionSample sample_;
  SensorReading reading_;  // the sensing oracle's noised sensors
};

}  // namespace hdc::sim
