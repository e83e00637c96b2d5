// policy.h — what hdc-track / hdc-eval / hdc-collect run in the simulator: the core's
// hdc::Policy (hdc/policy.h: state → the spec's joint-position targets per control tick), bound to the
// episode it runs in.
//
// SimPolicy adds one call to the core interface: bind(sim, ref), made by track_motion (and the
// collection worker, for its executor) after Sim::reset() and before reset(). It gives the
// policy what a real robot would not: the Sim (the oracle reads MuJoCo's full state and clock and
// the episode's latency; a weights file the episode's true latency and the sim's observation-noise
// stream) and the reference motion it tracks (the goals). One policy object runs many episodes
// and motions, one bind each. reset()/act() then get sim.state() and t = tick · control_dt.
//
// At tick k the sim is at time k·control_dt; the targets act from then on (after the sim's
// latency queue), so a policy aims at the reference at (k + 1)·control_dt (design.md:
// "the reference at the time the action will act"); aim_time(t) gives that time on the control
// grid. The adapter's PD turns targets into torques; a policy has no other way to move the robot.
#pragma once

#include <cmath>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "hdc/error.h"
#include "hdc/motion.h"
#include "hdc/policy.h"
#include "sim.h"

namespace hdc::sim {

class SimPolicy : public Policy {
 public:
  // The episode's sim and reference; both must outlive the episode (until the next bind).
  // reset()/act() before any bind return Status::State. Does not allocate.
  virtual void bind(Sim& sim, const ReferenceMotion& ref) {
    sim_ = &sim;
    ref_ = &ref;
  }
  // Network denoiser calls since construction (a DiT model's; 0 for an MLP, the oracle, PD):
  // what a tick costs beyond the observation, for the tools' reports.
  virtual uint64_t denoiser_calls() const noexcept { return 0; }

 protected:
  bool bound() const noexcept { return sim_ != nullptr && ref_ != nullptr; }
  Sim& sim() const noexcept { return *sim_; }
  const ReferenceMotion& ref() const noexcept { return *ref_; }
  // The time the targets of the tick at t act: the next control tick, (k + 1)·control_dt with
  // k = t / control_dt rounded (t = k·control_dt from track_motion), so it lies on the grid of
  // the reference's frames.
  double aim_time(double t) const noexcept {
    const double dt = sim_->control_dt();
    return static_cast<double>(std::lround(t / dt) + 1) * dt;
  }

 private:
  Sim* sim_ = nullptr;
  const ReferenceMotion* ref_ = nullptr;
};

// The reference joint angles at the next control tick as PD targets: no balance, no
// feed-forward. A baseline and a test policy (under PD alone the H1 does not stand, see
// docs/robot.md).
class ReferencePdPolicy final : public SimPolicy {
 public:
  explicit ReferencePdPolicy(const ReferenceMotion& shape_of) : sample_(shape_of.make_sample()) {}
  std::string name() const override { return "reference_pd"; }
  Status reset(const RobotState&) override { return bound() ? Status::Ok : Status::State; }
  Status act(const RobotState& state, double t, Eigen::Ref<Eigen::VectorXd> targets) override;

 private:
  MotionSample sample_;
};

}  // namespace hdc::sim
