// hdc/action_buffer.h — the rolling action buffer of streaming diffusion (Algorithm 1).
//
// T_a future actions, each at its own noise level. At the start of a tick the levels are
// [N/T_a, 2N/T_a, …, N]. tick() runs E denoiser evaluations; each jumps every action down by
// N/(T_a·E) levels with the DDPM posterior of NoiseSchedule. Action 0 is then clean: it is
// copied out and popped, and a fresh action is appended at level N, x_N = √(1−ᾱ_N) z
// (the normalized mean action noised to level N).
//
// The denoiser is any callable
//     void(const float* noisy /*[T_a*action_dim]*/, const int* levels /*[T_a]*/, float* pred)
// returning the network prediction (x̂_0 or ε̂, per `prediction`), so the buffer can be tested
// without a network. All storage is allocated at construction; reset() and tick() never
// allocate. The buffer owns its random generator (deterministic for a seed).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "hdc/error.h"
#include "hdc/rng.h"
#include "hdc/schedule.h"
#include "hdc/types.h"  // Prediction, Primer, Sampling

namespace hdc {

struct ActionBufferConfig {
  int action_dim = 19;
  int action_horizon = 4;  // T_a
  int evals_per_tick = 1;  // E
  Prediction prediction = Prediction::X0;
  Primer primer = Primer::Zero;
  uint64_t seed = 0;
  Sampling sampling = Sampling::Stochastic;
};

class ActionBuffer {
 public:
  ActionBuffer(const NoiseSchedule& schedule, const ActionBufferConfig& config)
      : schedule_(schedule), config_(config), rng_(config.seed) {
    const int n = schedule.num_levels(), ta = config.action_horizon, e = config.evals_per_tick;
    if (config.action_dim < 1)
      throw Error(Status::InvalidArgument, "action buffer: action_dim must be >= 1, got " +
                                               std::to_string(config.action_dim));
    if (ta < 1)
      throw Error(Status::InvalidArgument, "action buffer: action_horizon (T_a) must be >= 1, got " +
                                               std::to_string(ta));
    if (n % ta != 0)
      throw Error(Status::InvalidArgument, "action buffer: num_levels N = " + std::to_string(n) +
                                               " is not a multiple of action_horizon T_a = " +
                                               std::to_string(ta));
    if (e < 1 || (n / ta) % e != 0)
      throw Error(Status::InvalidArgument, "action buffer: evals_per_tick E = " + std::to_string(e) +
                                               " must be >= 1 and divide N/T_a = " + std::to_string(n / ta));
    jump_ = n / (ta * e);
    const size_t total = static_cast<size_t>(ta) * config.action_dim;
    x_.assign(total, 0.0f);
    pred_.assign(total, 0.0f);
    x0_.assign(static_cast<size_t>(config.action_dim), 0.0f);
    levels_.assign(static_cast<size_t>(ta), 0);
    reset();
  }

  const ActionBufferConfig& config() const noexcept { return config_; }
  const NoiseSchedule& schedule() const noexcept { return schedule_; }
  int action_dim() const noexcept { return config_.action_dim; }
  int action_horizon() const noexcept { return config_.action_horizon; }
  int evals_per_tick() const noexcept { return config_.evals_per_tick; }
  int levels_per_eval() const noexcept { return jump_; }  // N/(T_a·E)

  const float* actions() const noexcept { return x_.data(); }  // [T_a*action_dim], normalized
  const int* levels() const noexcept { return levels_.data(); }

  // Steady-state level of slot i at the start of a tick: (i+1)·N/T_a.
  int steady_level(int i) const noexcept { return (i + 1) * (schedule_.num_levels() / config_.action_horizon); }

  // Primes every slot at its steady-state level.
  void reset() noexcept {
    const int ad = config_.action_dim;
    for (int i = 0; i < config_.action_horizon; ++i) {
      levels_[i] = steady_level(i);
      fill_fresh(&x_[static_cast<size_t>(i) * ad], levels_[i]);
    }
  }

  void reseed(uint64_t seed) noexcept { rng_.reseed(seed); }

  // One control tick: E evaluations, then pop the clean action into `action_out`
  // (normalized, action_dim floats) and append a fresh one at level N.
  template <class Denoise>
  void tick(Denoise&& denoise, float* action_out) {
    const int ad = config_.action_dim, ta = config_.action_horizon;
    for (int e = 0; e < config_.evals_per_tick; ++e) {
      denoise(static_cast<const float*>(x_.data()), static_cast<const int*>(levels_.data()), pred_.data());
      for (int i = 0; i < ta; ++i) {
        float* xi = &x_[static_cast<size_t>(i) * ad];
        const float* pi = &pred_[static_cast<size_t>(i) * ad];
        const int k = levels_[i], s = k - jump_;
        if (config_.prediction == Prediction::Epsilon) {
          schedule_.epsilon_to_x0(xi, pi, k, x0_.data(), ad);
        } else {
          std::memcpy(x0_.data(), pi, sizeof(float) * ad);
          schedule_.clip(x0_.data(), ad);
        }
        const Posterior p = schedule_.posterior_unchecked(k, s);
        const bool noisy = config_.sampling == Sampling::Stochastic && s > 0 && p.sigma > 0.0;
        for (int j = 0; j < ad; ++j) {
          double v = p.c_x0 * x0_[j] + p.c_xt * xi[j];
          if (noisy) v += p.sigma * rng_.normal();
          xi[j] = static_cast<float>(v);
        }
        levels_[i] = s;
      }
    }
    // Slot 0 is now at level 0.
    std::memcpy(action_out, x_.data(), sizeof(float) * ad);
    std::memmove(x_.data(), x_.data() + ad, sizeof(float) * static_cast<size_t>(ta - 1) * ad);
    for (int i = 0; i + 1 < ta; ++i) levels_[i] = levels_[i + 1];
    levels_[ta - 1] = schedule_.num_levels();
    fill_fresh(&x_[static_cast<size_t>(ta - 1) * ad], schedule_.num_levels());
  }

 private:
  void fill_fresh(float* x, int level) noexcept {
    const int ad = config_.action_dim;
    if (config_.sampling == Sampling::Deterministic) {
      std::fill(x, x + ad, 0.0f);
      return;
    }
    const double scale = config_.primer == Primer::Noise ? 1.0 : std::sqrt(schedule_.one_minus_alpha_bar(level));
    for (int j = 0; j < ad; ++j) x[j] = static_cast<float>(scale * rng_.normal());
  }

  NoiseSchedule schedule_;  // small (2·(N+1) doubles); a copy keeps the buffer self-contained
  ActionBufferConfig config_;
  Rng rng_;
  int jump_ = 1;
  std::vector<float> x_;     // [T_a][action_dim]
  std::vector<float> pred_;  // denoiser output
  std::vector<float> x0_;    // one action's x̂_0
  std::vector<int> levels_;  // [T_a]
};

}  // namespace hdc
