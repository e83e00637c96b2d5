#include "track.h"

#include <algorithm>
#include <chrono>
#include <limits>

namespace hdc::sim {

TrackResult track_motion(Sim& sim, SimPolicy& policy, const ReferenceMotion& ref, const std::string& name,
                         uint64_t episode, const FrameHook& hook, int max_frames) {
  const int nb = sim.sim_model().num_bodies();
  if (ref.frame(0).body_pos.cols() != nb)
    throw Error(Status::Shape, "motion '" + name + "': reference has " + std::to_string(ref.frame(0).body_pos.cols()) +
                                   " bodies, the sim " + std::to_string(nb));
  if (std::abs(ref.dt() - sim.control_dt()) > 1e-9)
    throw Error(Status::InvalidArgument, "motion '" + name + "': reference rate differs from the control rate");
  const MotionSample& f0 = ref.frame(0);
  sim.reset_to_reference(f0, episode);
  TrackResult out;
  MotionScorer scorer(nb);
  const int T = max_frames > 0 ? std::min(max_frames, ref.num_frames()) : ref.num_frames();
  scorer.reset(name, T);
  policy.bind(sim, ref);
  if (policy.reset(sim.state()) != Status::Ok) {
    scorer.add_frame(sim.body_positions(), f0.body_pos);
    scorer.fail_now();
    out.metrics = scorer.finish();
    out.metrics.dr = sim.dr();
    return out;
  }
  out.tick_seconds.reserve(static_cast<size_t>(T));
  Eigen::VectorXd targets = sim.state().q;
  for (int k = 0; k < T; ++k) {
    const MotionSample& rk = ref.frame(k);
    const bool ok = scorer.add_frame(sim.body_positions(), rk.body_pos);
    if (hook) hook(sim, rk);
    if (!ok || k == T - 1) break;
    const auto t0 = std::chrono::steady_clock::now();
    const Status st = policy.act(sim.state(), k * sim.control_dt(), targets);
    out.tick_seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (st != Status::Ok || !targets.allFinite()) {
      scorer.fail_now();
      break;
    }
    sim.set_targets(targets);
    sim.step();
  }
  out.metrics = scorer.finish();
  out.metrics.dr = sim.dr();
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

}  // namespace hdc::sim
