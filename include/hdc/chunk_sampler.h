// hdc/chunk_sampler.h — full-sequence sampling of an action chunk: the DDPM / DDIM baselines
// (docs/design.md, "Baselines").
//
// One plan: all T_a actions of the chunk at the same level. x ← x_N (stochastic: z ~ N(0, I)
// per element from the sampler's Rng, float64 normal rounded to float; deterministic: 0), then
// for each jump k → s of the level sequence
//     k = N, N−J, …, J, J = N/S, s = k − J   (steps = S calls; ddpm with S = N: s = k − 1)
// pred = denoise(x, [k]·T_a); x̂_0 = clip(pred) (x0 prediction) or epsilon_to_x0(x, pred, k)
// (epsilon prediction, clipped), and
//     ddpm   x ← c_x0·x̂_0 + c_xt·x (+ σ·z when stochastic, s > 0 and σ > 0): the posterior of
//            NoiseSchedule, exactly ActionBuffer's update;
//     ddim   x ← √ᾱ_s·x̂_0 + √(1−ᾱ_s)·ε̂, ε̂ = (x − √ᾱ_k·x̂_0)/√(1−ᾱ_k) (η = 0, ε̂ always from
//            x̂_0, so clip and both predictions behave alike); s = 0: x ← x̂_0;
// each element combined in double and rounded to float. The plan is the final x.
//
// Tick rule (used by hdc::Controller): when needs_plan() (after reset(), or once `execute`
// actions of the plan were taken) the caller encodes the history and calls plan(); next()
// then hands out plan action [used++]. execute = 1 re-plans every tick, execute = T_a runs
// the chunk open loop.
//
// The denoiser is any callable
//     void(const float* noisy /*[T_a*action_dim]*/, const int* levels /*[T_a]*/, float* pred)
// (as for ActionBuffer), so the sampler is testable without a network. All storage is
// allocated at construction; reset(), plan() and next() never allocate.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "hdc/error.h"
#include "hdc/rng.h"
#include "hdc/schedule.h"
#include "hdc/types.h"  // Prediction, Sampler, Sampling

namespace hdc {

struct ChunkSamplerConfig {
  int action_dim = 19;
  int action_horizon = 4;           // T_a
  Sampler sampler = Sampler::Ddpm;  // Ddpm or Ddim
  int steps = 16;                   // denoiser calls per plan: N (ddpm) or S | N (ddim)
  int execute = 1;                  // 1..T_a
  Prediction prediction = Prediction::X0;
  uint64_t seed = 0;
  Sampling sampling = Sampling::Stochastic;
};

class ChunkSampler {
 public:
  // Throws Error(InvalidArgument) naming the field for an invalid combination.
  ChunkSampler(const NoiseSchedule& schedule, const ChunkSamplerConfig& config)
      : schedule_(schedule), config_(config), rng_(config.seed) {
    const int n = schedule.num_levels(), ta = config.action_horizon, st = config.steps;
    if (config.action_dim < 1)
      throw Error(Status::InvalidArgument, "chunk sampler: action_dim must be >= 1, got " +
                                               std::to_string(config.action_dim));
    if (ta < 1)
      throw Error(Status::InvalidArgument, "chunk sampler: action_horizon (T_a) must be >= 1, got " +
                                               std::to_string(ta));
    if (config.sampler == Sampler::Ddpm || config.sampler == Sampler::Ddim) {
      if (st < 1 || st > n || n % st != 0)
        throw Error(Status::InvalidArgument, "chunk sampler: inference.steps = " + std::to_string(st) +
                                                 " must be in [1, " + std::to_string(n) + "] and divide N = " +
                                                 std::to_string(n));
    } else {
      throw Error(Status::InvalidArgument, "chunk sampler: sampler must be ddpm or ddim (streaming is ActionBuffer)");
    }
    if (config.execute < 1 || config.execute > ta)
      throw Error(Status::InvalidArgument, "chunk sampler: inference.execute = " + std::to_string(config.execute) +
                                               " must be in [1, T_a = " + std::to_string(ta) + "]");
    jump_ = n / st;
    const size_t total = static_cast<size_t>(ta) * config.action_dim;
    x_.assign(total, 0.0f);
    pred_.assign(total, 0.0f);
    x0_.assign(total, 0.0f);
    levels_.assign(static_cast<size_t>(ta), n);
    reset();
  }

  const ChunkSamplerConfig& config() const noexcept { return config_; }
  const NoiseSchedule& schedule() const noexcept { return schedule_; }
  int action_dim() const noexcept { return config_.action_dim; }
  int action_horizon() const noexcept { return config_.action_horizon; }
  int calls_per_plan() const noexcept { return config_.steps; }
  int execute() const noexcept { return config_.execute; }
  int levels_per_step() const noexcept { return jump_; }  // 1 (ddpm) or J = N/S (ddim)
  bool needs_plan() const noexcept { return !planned_ || used_ >= config_.execute; }
  int used() const noexcept { return used_; }                   // actions of the plan handed out
  const float* plan_actions() const noexcept { return x_.data(); }  // [T_a*action_dim], normalized
  const int* levels() const noexcept { return levels_.data(); }     // the last call's levels

  // Drops the plan: the next tick plans.
  void reset() noexcept {
    planned_ = false;
    used_ = 0;
  }
  void reseed(uint64_t seed) noexcept { rng_.reseed(seed); }

  // One plan: steps denoiser calls (against the memory the caller encoded), x_N drawn first.
  template <class Denoise>
  void plan(Denoise&& denoise) {
    const int ad = config_.action_dim, ta = config_.action_horizon, n = schedule_.num_levels();
    const size_t total = static_cast<size_t>(ta) * ad;
    const bool stochastic = config_.sampling == Sampling::Stochastic;
    for (size_t i = 0; i < total; ++i) x_[i] = stochastic ? static_cast<float>(rng_.normal()) : 0.0f;
    for (int k = n; k > 0; k -= jump_) {
      const int s = k - jump_;
      std::fill(levels_.begin(), levels_.end(), k);
      denoise(static_cast<const float*>(x_.data()), static_cast<const int*>(levels_.data()), pred_.data());
      if (config_.prediction == Prediction::Epsilon) {
        schedule_.epsilon_to_x0(x_.data(), pred_.data(), k, x0_.data(), static_cast<int>(total));
      } else {
        std::memcpy(x0_.data(), pred_.data(), sizeof(float) * total);
        schedule_.clip(x0_.data(), static_cast<int>(total));
      }
      if (config_.sampler == Sampler::Ddpm) {
        const Posterior p = schedule_.posterior_unchecked(k, s);
        const bool noisy = stochastic && s > 0 && p.sigma > 0.0;
        for (size_t i = 0; i < total; ++i) {
          double v = p.c_x0 * x0_[i] + p.c_xt * x_[i];
          if (noisy) v += p.sigma * rng_.normal();
          x_[i] = static_cast<float>(v);
        }
      } else if (s == 0) {
        std::memcpy(x_.data(), x0_.data(), sizeof(float) * total);
      } else {
        schedule_.ddim_step(x_.data(), x0_.data(), k, s, x_.data(), static_cast<int>(total));
      }
    }
    planned_ = true;
    used_ = 0;
  }

  // The next action of the plan (normalized, action_dim floats). Precondition: !needs_plan().
  void next(float* action_out) noexcept {
    const int ad = config_.action_dim;
    std::memcpy(action_out, &x_[static_cast<size_t>(used_) * ad], sizeof(float) * ad);
    ++used_;
  }

 private:
  NoiseSchedule schedule_;
  ChunkSamplerConfig config_;
  Rng rng_;
  int jump_ = 1;
  bool planned_ = false;
  int used_ = 0;
  std::vector<float> x_;     // [T_a][action_dim]: the chunk being denoised, then the plan
  std::vector<float> pred_;  // denoiser output
  std::vector<float> x0_;    // x̂_0 of the chunk
  std::vector<int> levels_;  // [T_a], all equal
};

}  // namespace hdc
