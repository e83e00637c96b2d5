// hdc_policy.h — the HDC controller as the H1 adapter's hdc::Policy (hdc/policy.h): the measured
// RobotState and the reference motion at t + control_dt go through the ObservationBuilder (the
// one definition of an observation) into hdc::Controller::step, whose action is the 19 joint
// targets. The reference motion and the robot's latency are given at construction.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "h1_adapter.h"
#include "hdc/compat.h"
#include "hdc/controller.h"
#include "hdc/motion.h"
#include "hdc/observation.h"

namespace hdc::h1 {

class HdcPolicy final : public Policy {
 public:
  // The model must fit the robot: the core's model↔robot check (hdc/compat.h) compares its
  // hdc.config "robot", "control_hz" and "observation" (goal, joints, bodies, IMU body) and its
  // obs_dim / action_dim with the spec, and gives the goal set and the optional observation
  // terms. `source` (the weights file) names the model in errors. latency_s is the robot's
  // measured control latency, required (>= 0) by models with the latency term; models with the
  // prev_action term see the last targets this policy returned (q at reset). Throws
  // hdc::Error (Format) naming the file and the first field that does not fit the robot,
  // (InvalidArgument) if a latency-term model gets no latency.
  HdcPolicy(std::shared_ptr<const Model> model, const std::string& source, std::shared_ptr<const RobotModel> robot,
            ReferenceMotion motion, const ControllerParams& params = {}, double latency_s = -1.0);

  // The weights file's name (as the simulator's ControllerPolicy names it).
  std::string name() const override { return name_; }
  Status reset(const RobotState& state) override;
  Status act(const RobotState& state, double t, Eigen::Ref<Eigen::VectorXd> target) override;

  // The status of the last reset()/act() (what they returned).
  Status last_status() const noexcept { return last_; }
  const Controller& controller() const noexcept { return controller_; }
  const ReferenceMotion& motion() const noexcept { return motion_; }

 private:
  bool observe(const RobotState& state, double t) noexcept;

  std::string name_;
  ModelObservation fit_;  // before builder_: it is built from it
  Controller controller_;
  ReferenceMotion motion_;
  ObservationBuilder builder_;
  MotionSample ref_;
  std::vector<float> obs_, action_;
  double dt_;
  Status last_ = Status::Ok;
};

}  // namespace hdc::h1
