// hdc/obs_noise.h — observation noise for data collection and evaluation (OmniH2O style):
// obs[i] += U(−1, 1) · scale(term of i) · level, drawn from a seeded hdc::Rng.
#pragma once

#include "hdc/observation.h"
#include "hdc/rng.h"

namespace hdc {

// Per-term scales (facts §4.4, noise_teleop.yaml); goal covers the whole g_t block.
struct ObservationNoiseScales {
  double dof_pos = 0.01;
  double dof_vel = 0.1;
  double ang_vel = 0.5;
  double gravity = 0.1;
  double goal = 0.05;
};

class ObservationNoise {
 public:
  // Throws hdc::Error(InvalidArgument) for a negative or non-finite scale or level.
  ObservationNoise(const ObservationLayout& layout, const ObservationNoiseScales& scales = {}, double level = 1.0);

  const ObservationNoiseScales& scales() const noexcept { return scales_; }
  double level() const noexcept { return level_; }
  // Adds noise to one observation of layout().dim floats. No allocation.
  void apply(float* obs, Rng& rng) const noexcept;

 private:
  ObservationLayout layout_;
  ObservationNoiseScales scales_;
  double level_;
};

}  // namespace hdc
