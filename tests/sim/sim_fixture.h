// The H1 robot and MuJoCo model that the simulation tests share (loaded once per process).
#pragma once

#include <memory>

#include "hdc/kinematics.h"
#include "sim.h"

namespace hdc_test {

inline std::shared_ptr<const hdc::RobotModel> robot() {
  static auto r = hdc::RobotModel::load(hdc::sim::default_spec_path());
  return r;
}

inline std::shared_ptr<const hdc::sim::SimModel> sim_model() {
  static auto m = std::make_shared<const hdc::sim::SimModel>(hdc::sim::default_scene_path(),
                                                             hdc::sim::RobotConfig::from_spec(robot()->spec()));
  return m;
}

}  // namespace hdc_test
