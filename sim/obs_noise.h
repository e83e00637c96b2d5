// hdc/obs_noise.h — observation noise for data collection and evaluation (OmniH2O style):
// obs[i] += U(−1, 1) · scale(term of i) · level, drawn from a seeded hdc::Rng.
#pragma once

#include <array>
#include <utility>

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

// The terms by name (the names of hdc-eval --obs-noise-terms and the recipe's obs_noise_terms),
// in layout order: the one list that parsers and checks walk.
inline constexpr std::array<std::pair<const char*, double ObservationNoiseScales::*>, 5> kObservationNoiseTerms{{
    {"dof_pos", &ObservationNoiseScales::dof_pos},
    {"dof_vel", &ObservationNoiseScales::dof_vel},
    {"ang_vel", &ObservationNoiseScales::ang_vel},
    {"gravity", &ObservationNoiseScales::gravity},
    {"goal", &ObservationNoiseScales::goal}}};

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
