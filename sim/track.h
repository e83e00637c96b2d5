// track.h — one reference motion tracked by a policy in the simulator, scored frame by frame.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "hdc/motion.h"
#include "metrics.h"
#include "policy.h"
#include "sim.h"

namespace hdc::sim {

// Called once per scored control frame k with the sim at time k·control_dt and the reference
// frame k (e.g. to render a video frame).
using FrameHook = std::function<void(Sim& sim, const MotionSample& ref)>;

struct TrackResult {
  MotionResult metrics;
  std::vector<double> tick_seconds;  // wall time of each Policy::act call
};

// Starts the episode at the motion's first frame, or at home under it when the robot cannot stand
// there (Sim::reset_to_reference; episode `episode` of the sim's seed: its DR sample), binds the policy to the sim and ref and resets it with sim.state(), then for
// k = 0 .. num_frames − 1: scores the robot against reference frame k, stops at a failure, and
// (except after the last frame) runs one policy tick (act(sim.state(), k·control_dt, targets))
// and one control period.
// max_frames > 0 tracks only the motion's first max_frames frames (scored as the whole motion).
TrackResult track_motion(Sim& sim, SimPolicy& policy, const ReferenceMotion& ref, const std::string& name,
                         uint64_t episode = 0, const FrameHook& hook = {}, int max_frames = 0);

// Median of a sample (NaN when empty).
double median(std::vector<double> values);

}  // namespace hdc::sim
