// metrics.h — motion-tracking metrics with the PHC / OmniH2O definitions (design.md "Metrics",
// docs/robot.md "Tracking metrics": compute_metrics_lite).
//
// Per control frame t, robot body positions p_tj and reference positions p̂_tj (world, metres)
// over the spec's full body set (pelvis first):
//   E_g-mpjpe = mean_tj ‖p_tj − p̂_tj‖                               [mm]
//   E_mpjpe   = the same after subtracting each side's pelvis (body 0) [mm]
//   E_vel     = mean_t mean_j ‖Δp_tj − Δp̂_tj‖,   Δp_t = p_{t+1} − p_t          [mm/frame]
//   E_acc     = mean_t mean_j ‖Δ²p_tj − Δ²p̂_tj‖, Δ²p_t = p_{t−1} − 2p_t + p_{t+1} [mm/frame²]
// A motion fails at the first frame where mean_j ‖p_tj − p̂_tj‖ > 0.5 m or the pelvis is
// below 0.5 m; frames up to and including that one are scored. Pooling concatenates the
// frames of all motions (frame-weighted, not a mean of per-motion means), over all motions
// and over the successful ones.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "domain_randomization.h"

namespace hdc::sim {

struct MetricThresholds {
  double max_mean_distance = 0.5;  // [m]
  double min_pelvis_height = 0.5;  // [m]
  int root_index = 0;              // pelvis in the body set
};

// Sums and counts, so that motions pool exactly like concatenated PHC arrays.
struct MetricSums {
  double g = 0, l = 0;  // Σ over frames·bodies of ‖·‖ [mm]
  long n_pos = 0;       // frames·bodies
  double vel = 0;       // Σ over frames of mean_j ‖·‖ [mm/frame]
  long n_vel = 0;
  double acc = 0;
  long n_acc = 0;

  void add(const MetricSums& o);
  double mpjpe_g_mm() const;  // NaN when empty
  double mpjpe_mm() const;
  double vel_mm() const;
  double acc_mm() const;
};

struct MotionResult {
  std::string name;
  bool success = false;
  int frames = 0;        // frames scored
  int total_frames = 0;  // frames of the reference
  int fail_frame = -1;   // first failing frame, −1 if none
  DrSample dr;  // the episode's DR sample, latency included (nominal in clean; empty scales before a rollout)
  MetricSums sums;
};

// Scores one motion frame by frame; allocation-free after construction.
class MotionScorer {
 public:
  explicit MotionScorer(int num_bodies, MetricThresholds thresholds = {});
  void reset(const std::string& name, int total_frames);
  // Adds frame t (3 × num_bodies each). Returns false when the motion has failed at this
  // frame (the frame is still scored) or had failed before (then it is ignored).
  bool add_frame(const Eigen::Ref<const Eigen::Matrix3Xd>& robot, const Eigen::Ref<const Eigen::Matrix3Xd>& ref);
  bool failed() const noexcept { return result_.fail_frame >= 0; }
  // Marks a failure at the last scored frame (the policy gave up, e.g. a non-finite action).
  void fail_now() noexcept;
  double last_mean_distance() const noexcept { return last_mean_distance_; }  // [m]
  // Finishes the motion: success = no failure and every reference frame scored.
  const MotionResult& finish();
  const MotionResult& result() const noexcept { return result_; }

 private:
  int nb_;
  MetricThresholds th_;
  MotionResult result_;
  Eigen::Matrix3Xd p_[3], r_[3];  // last three robot / reference frames (ring)
  int count_ = 0;
  double last_mean_distance_ = 0;
};

struct PooledMetrics {
  int motions = 0, successes = 0;
  double success_rate = 0;  // successes / motions
  MetricSums all, succ;
};
PooledMetrics pool(const std::vector<MotionResult>& results);

}  // namespace hdc::sim
