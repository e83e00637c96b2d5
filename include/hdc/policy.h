// hdc/policy.h — the one Policy interface: what turns a robot's measured state into joint-position
// targets once per control tick. The H1 adapter runs one in its Control phase (HdcPolicy, the
// hold-pose policy: examples/h1_sdk), the simulator's tools run one per episode (the oracle, a
// weights file, reference PD: sim/policy.h, which adds a bind() to the episode's Sim).
//
// The contract:
//   reset(state)          starts an episode (the simulator: the robot just placed at the
//                         reference's first frame; the H1 adapter: Control starts). May allocate.
//   act(state, t, targets) one control tick at t seconds after reset (the simulator passes
//                         tick · control_dt): writes num_joints targets, URDF order. Never
//                         allocates (it runs inside the H1 adapter's real-time tick, whose
//                         test counts allocations).
// A non-Ok Status is the policy's failure: the simulator ends the motion as failed (at its first
// frame for reset), the H1 adapter latches the e-stop and goes to Damping. Non-finite targets
// with Ok are not a failure of the policy: the H1 safety layer holds them, the simulator scores
// the motion as failed. No MuJoCo here: the interface belongs to the core.
#pragma once

#include <string>

#include <Eigen/Core>

#include "hdc/error.h"
#include "hdc/robot_state.h"

namespace hdc {

class Policy {
 public:
  virtual ~Policy() = default;
  // Short name for tables, JSON and logs ("oracle", a weights file name, "hold_pose", ...).
  virtual std::string name() const = 0;
  virtual Status reset(const RobotState& state) = 0;
  virtual Status act(const RobotState& state, double t, Eigen::Ref<Eigen::VectorXd> targets) = 0;
};

}  // namespace hdc
