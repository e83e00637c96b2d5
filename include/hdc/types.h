// hdc/types.h — small enums shared by the model configuration (model_config.h), the action
// buffer (action_buffer.h) and the chunk sampler (chunk_sampler.h), with their hdc.config spellings.
#pragma once

namespace hdc {

// What the network predicts: the clean action x̂_0 or the noise ε̂ (hdc.config "model.prediction").
enum class Prediction { X0 = 0, Epsilon = 1 };
// "zero": x_k = √(1−ᾱ_k) z (the normalized mean action, 0, noised to level k).
// "noise": x_k = z (a unit-variance sample, as if x_0 ~ N(0, I), at every level).
enum class Primer { Zero = 0, Noise = 1 };
// "stochastic": the DDPM posterior's σ z in every jump, primed and appended actions drawn as
// the primer says (design.md). "deterministic": every draw replaced by its mean, 0 (σ = 0,
// primed and appended actions at the normalized mean action): the same network, a
// noise-free closed loop (docs/experiments/deterministic-sampling.md).
enum class Sampling { Stochastic = 0, Deterministic = 1 };

// hdc.config "model.kind": the DiT denoiser (default) or the single-step MLP baseline (mlp.h).
enum class ModelKind { DiT = 0, Mlp = 1 };
// hdc.config "inference.sampler" of a DiT (docs/design.md, "Baselines"): HDC's streaming
// diffusion (Algorithm 1, action_buffer.h; the default), or full-sequence sampling of the whole
// chunk at one level (chunk_sampler.h) with DDPM's N steps or DDIM's S steps.
enum class Sampler { Streaming = 0, Ddpm = 1, Ddim = 2 };

inline const char* model_kind_name(ModelKind k) noexcept { return k == ModelKind::DiT ? "dit" : "mlp"; }
inline const char* sampler_name(Sampler s) noexcept {
  return s == Sampler::Streaming ? "streaming" : s == Sampler::Ddpm ? "ddpm" : "ddim";
}
inline const char* prediction_name(Prediction p) noexcept { return p == Prediction::X0 ? "x0" : "epsilon"; }
inline const char* primer_name(Primer p) noexcept { return p == Primer::Zero ? "zero" : "noise"; }
inline const char* sampling_name(Sampling s) noexcept { return s == Sampling::Stochastic ? "stochastic" : "deterministic"; }

}  // namespace hdc
