// obs_noise.h — the paper's observation noise for data collection and evaluation (OmniH2O
// style): obs[i] += U(−1, 1) · scale(term of i) · level, drawn from a seeded hdc::Rng. An
// evaluation concern, so it lives in hdc::sim; the default scales and the terms they cover are
// the core's layout table (hdc/observation.h, kObservationNoiseGroups / kObservationTerms).
#pragma once

#include <array>
#include <utility>

#include "hdc/observation.h"
#include "hdc/rng.h"

namespace hdc {

// Per-group scales, default the paper's (kObservationNoiseGroups); goal covers the whole g_t block.
struct ObservationNoiseScales {
  double dof_pos = kObservationNoiseGroups[0].scale;
  double dof_vel = kObservationNoiseGroups[1].scale;
  double ang_vel = kObservationNoiseGroups[2].scale;
  double gravity = kObservationNoiseGroups[3].scale;
  double goal = kObservationNoiseGroups[4].scale;
};

// The groups by name (the names of hdc-eval --obs-noise-terms and the recipe's obs_noise_terms),
// in layout order: the one list that parsers and checks walk.
inline constexpr std::array<std::pair<const char*, double ObservationNoiseScales::*>, 5> kObservationNoiseTerms{{
    {kObservationNoiseGroups[0].name, &ObservationNoiseScales::dof_pos},
    {kObservationNoiseGroups[1].name, &ObservationNoiseScales::dof_vel},
    {kObservationNoiseGroups[2].name, &ObservationNoiseScales::ang_vel},
    {kObservationNoiseGroups[3].name, &ObservationNoiseScales::gravity},
    {kObservationNoiseGroups[4].name, &ObservationNoiseScales::goal}}};

class ObservationNoise {
 public:
  // Throws hdc::Error(InvalidArgument) for a negative or non-finite scale or level.
  ObservationNoise(const ObservationLayout& layout, const ObservationNoiseScales& scales = {}, double level = 1.0);

  const ObservationNoiseScales& scales() const noexcept { return scales_; }
  double level() const noexcept { return level_; }
  // Adds noise to one observation of layout().dim floats, term by term in layout order (the
  // optional terms get none: they are not sensor readings). No allocation.
  void apply(float* obs, Rng& rng) const noexcept;

 private:
  ObservationLayout layout_;
  ObservationNoiseScales scales_;
  double level_;
};

}  // namespace hdc
