// policy.h — what hdc-track / hdc-eval / hdc-collect run in the simulator: anything that turns
// the robot's state and a reference motion into 19 joint-position targets per control tick.
//
// At tick k the sim is at time k·control_dt; the targets act from then on (after the sim's
// latency queue), so a policy aims at the reference at (k + 1)·control_dt (design.md:
// "the reference at the time the action will act"). The adapter's PD turns targets into
// torques; a policy has no other way to move the robot.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "hdc/error.h"
#include "hdc/motion.h"
#include "sim.h"

namespace hdc::sim {

class Policy {
 public:
  virtual ~Policy() = default;
  // Short name for tables and JSON ("oracle", a weights file name, ...).
  virtual std::string name() const = 0;
  // Starts an episode; called right after Sim::reset() placed the robot at ref.frame(0).
  // A non-Ok status fails the motion at its first frame.
  virtual Status reset(Sim& sim, const ReferenceMotion& ref) = 0;
  // One control tick: writes num_joints targets. Must not allocate. A non-Ok status (e.g. a
  // non-finite network output) ends the motion as a failure.
  virtual Status act(Sim& sim, const ReferenceMotion& ref, int tick, Eigen::Ref<Eigen::VectorXd> targets) = 0;
};

// The reference joint angles at t + control_dt as PD targets: no balance, no feed-forward.
// A baseline and a test policy (under PD alone the H1 does not stand, see docs/robot.md).
class ReferencePdPolicy final : public Policy {
 public:
  explicit ReferencePdPolicy(const ReferenceMotion& shape_of) : sample_(shape_of.make_sample()) {}
  std::string name() const override { return "reference_pd"; }
  Status reset(Sim&, const ReferenceMotion&) override { return Status::Ok; }
  Status act(Sim& sim, const ReferenceMotion& ref, int tick, Eigen::Ref<Eigen::VectorXd> targets) override;

 private:
  MotionSample sample_;
};

}  // namespace hdc::sim
