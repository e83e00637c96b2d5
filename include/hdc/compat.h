// hdc/compat.h — the one model↔robot compatibility check: does this weights file run on this
// robot? Used wherever a model meets a robot: the C API (hdc_obs_builder_create_for_model), the
// tools (hdc::sim::ControllerPolicy, hdc-collect --executor) and the H1 adapter (HdcPolicy).
#pragma once

#include <string>

#include "hdc/model.h"
#include "hdc/robot.h"

namespace hdc {

// What a model's hdc.config "observation" section asks the ObservationBuilder for.
struct ModelObservation {
  BodySet goal = BodySet::ThreePoint;
  ObservationTerms terms;  // "observation.latency" / "observation.prev_action"
};

// Checks the model's hdc.config against the robot spec, in this order: "robot" = spec.robot,
// "control_hz" = 1 / spec.control_dt, an "observation" section whose "goal" is 3point or full,
// "joints" = the spec's joint names in order, "bodies" = the spec's body set of that goal,
// "imu_body" = spec.imu_body, then model.obs_dim = the observation's dimension (with its
// optional terms) and model.action_dim = the joint count. Returns the goal set and the terms;
// throws hdc::Error(Format) naming `source` (the weights file) and the first mismatching field.
ModelObservation check_model_observation(const Model& model, const std::string& source, const RobotSpec& spec);

}  // namespace hdc
