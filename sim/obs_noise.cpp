// The paper's observation noise (obs_noise.h).
#include "obs_noise.h"

#include <cmath>
#include <string>

#include "hdc/error.h"

namespace hdc {

ObservationNoise::ObservationNoise(const ObservationLayout& layout, const ObservationNoiseScales& scales, double level)
    : layout_(layout), scales_(scales), level_(level) {
  auto check = [](const char* name, double v) {
    if (!(v >= 0) || !std::isfinite(v))
      throw Error(Status::InvalidArgument, std::string("ObservationNoise: ") + name + " must be finite and >= 0");
  };
  for (const auto& [name, member] : kObservationNoiseTerms) check(name, scales.*member);
  check("level", level);
}

void ObservationNoise::apply(float* obs, Rng& rng) const noexcept {
  // Term by term in layout order: the draws come in the order of the observation's floats.
  for (std::size_t t = 0; t < kObservationTerms.size(); ++t) {
    const int group = kObservationTerms[t].noise;
    if (group < 0 || layout_.offset[t] < 0) continue;
    const double s = scales_.*(kObservationNoiseTerms[static_cast<std::size_t>(group)].second) * level_;
    const int begin = layout_.offset[t], end = begin + layout_.size[t];
    for (int i = begin; i < end; ++i) obs[i] += static_cast<float>(rng.uniform(-1.0, 1.0) * s);
  }
}

}  // namespace hdc
