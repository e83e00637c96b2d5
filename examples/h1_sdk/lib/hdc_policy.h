// hdc_policy.h — the HDC controller as the H1 adapter's Policy: the measured RobotState and the
// reference motion at t + control_dt go through the ObservationBuilder (the one definition of an
// observation) into hdc::Controller::step, whose action is the 19 joint targets.
#pragma once

#include <memory>
#include <vector>

#include "h1_adapter.h"
#include "hdc/controller.h"
#include "hdc/motion.h"
#include "hdc/observation.h"

namespace hdc::h1 {

class HdcPolicy final : public Policy {
 public:
  // The goal set follows from the model's obs_dim (71: 3-point, 251: full). Throws hdc::Error
  // (Shape) if the model's obs_dim / action_dim do not fit the robot.
  HdcPolicy(std::shared_ptr<const Model> model, std::shared_ptr<const RobotModel> robot, ReferenceMotion motion,
            const ControllerParams& params = {});

  bool reset(const RobotState& state) override;
  bool step(const RobotState& state, double t, Eigen::Ref<Eigen::VectorXd> target) override;

  Status last_status() const noexcept { return last_; }
  const Controller& controller() const noexcept { return controller_; }
  const ReferenceMotion& motion() const noexcept { return motion_; }

 private:
  bool observe(const RobotState& state, double t) noexcept;

  Controller controller_;
  ReferenceMotion motion_;
  ObservationBuilder builder_;
  MotionSample ref_;
  std::vector<float> obs_, action_;
  double dt_;
  Status last_ = Status::Ok;
};

}  // namespace hdc::h1
