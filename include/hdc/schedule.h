// hdc/schedule.h — the discrete diffusion noise schedule (docs/design.md, "Noise schedule").
//
// Levels k = 0..N, level 0 is clean. ᾱ_k is kept in double precision; the per-element
// operations take float arrays (the network works in float32) but combine in double.
//
//   ᾱ_0 = 1, ᾱ_k = ∏_{i≤k} (1 − β_i)
//   noising          x_k = √ᾱ_k x_0 + √(1−ᾱ_k) ε
//   ε → x0           x̂_0 = (x_k − √(1−ᾱ_k) ε̂) / √ᾱ_k        (optional clip to ±clip_sample)
//   jump k → s       x_s = c0 x̂_0 + ct x_k + σ z             (DDPM posterior)
//   DDIM (η = 0)     x_s = √ᾱ_s x̂_0 + √(1−ᾱ_s) ε̂
//
// Construction validates the configuration and throws hdc::Error(InvalidArgument);
// all other members are noexcept and allocation-free.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "hdc/error.h"

namespace hdc {

enum class BetaSchedule { Linear = 0, SquaredCosCapV2 = 1 };

inline const char* beta_schedule_name(BetaSchedule s) noexcept {
  return s == BetaSchedule::Linear ? "linear" : "squaredcos_cap_v2";
}

struct ScheduleConfig {
  int num_levels = 16;
  BetaSchedule beta_schedule = BetaSchedule::SquaredCosCapV2;
  double beta_start = 1e-4;  // used by "linear" only
  double beta_end = 0.02;    // used by "linear" only
  double clip_sample = 0.0;  // 0 = off; otherwise x̂_0 is clipped to ±clip_sample
};

// Coefficients of the jump k → s: x_s = c_x0 x̂_0 + c_xt x_k + sigma z.
struct Posterior {
  double c_x0 = 0.0;
  double c_xt = 0.0;
  double sigma = 0.0;
};

class NoiseSchedule {
 public:
  // Largest N accepted; a far larger N is almost certainly a corrupt config.
  static constexpr int kMaxLevels = 100000;

  explicit NoiseSchedule(const ScheduleConfig& config) : config_(config) {
    const int n = config.num_levels;
    if (n < 1 || n > kMaxLevels)
      throw Error(Status::InvalidArgument,
                  "schedule.num_levels must be in [1, " + std::to_string(kMaxLevels) + "], got " +
                      std::to_string(n));
    if (!(config.clip_sample >= 0.0) || !std::isfinite(config.clip_sample))
      throw Error(Status::InvalidArgument, "schedule.clip_sample must be finite and >= 0");
    betas_.assign(static_cast<size_t>(n) + 1, 0.0);
    if (config.beta_schedule == BetaSchedule::Linear) {
      const double b0 = config.beta_start, b1 = config.beta_end;
      if (!(b0 > 0.0 && b0 < 1.0))
        throw Error(Status::InvalidArgument, "schedule.beta_start must be in (0, 1), got " + fmt(b0));
      if (!(b1 > 0.0 && b1 < 1.0))
        throw Error(Status::InvalidArgument, "schedule.beta_end must be in (0, 1), got " + fmt(b1));
      if (b0 > b1)
        throw Error(Status::InvalidArgument,
                    "schedule.beta_start (" + fmt(b0) + ") must not exceed beta_end (" + fmt(b1) + ")");
      for (int i = 1; i <= n; ++i)
        betas_[i] = n == 1 ? b0 : b0 + (i - 1) * (b1 - b0) / (n - 1);
    } else if (config.beta_schedule == BetaSchedule::SquaredCosCapV2) {
      const double pi = 3.14159265358979323846;
      auto abar = [pi](double t) {
        const double c = std::cos((t + 0.008) / 1.008 * pi / 2.0);
        return c * c;
      };
      for (int i = 1; i <= n; ++i) {
        const double b = 1.0 - abar(static_cast<double>(i) / n) / abar(static_cast<double>(i - 1) / n);
        betas_[i] = b < 0.999 ? b : 0.999;
      }
    } else {
      throw Error(Status::InvalidArgument, "schedule.beta_schedule is not a known schedule");
    }
    alpha_bar_.assign(static_cast<size_t>(n) + 1, 1.0);
    log_alpha_bar_.assign(static_cast<size_t>(n) + 1, 0.0);
    for (int i = 1; i <= n; ++i) {
      if (!(betas_[i] > 0.0 && betas_[i] < 1.0))
        throw Error(Status::InvalidArgument, "schedule beta_" + std::to_string(i) + " = " + fmt(betas_[i]) +
                                                 " is outside (0, 1)");
      alpha_bar_[i] = alpha_bar_[i - 1] * (1.0 - betas_[i]);
      log_alpha_bar_[i] = log_alpha_bar_[i - 1] + std::log1p(-betas_[i]);
    }
  }

  const ScheduleConfig& config() const noexcept { return config_; }
  int num_levels() const noexcept { return config_.num_levels; }

  // β_i for i = 1..N (β_0 is defined as 0).
  double beta(int i) const noexcept { return betas_[static_cast<size_t>(i)]; }
  // ᾱ_k for k = 0..N. Precondition: 0 <= k <= N (see valid_level).
  double alpha_bar(int k) const noexcept { return alpha_bar_[static_cast<size_t>(k)]; }
  bool valid_level(int k) const noexcept { return k >= 0 && k <= config_.num_levels; }

  // Posterior coefficients of the jump from → to. Throws unless 0 <= to < from <= N.
  Posterior posterior(int from, int to) const {
    if (!valid_level(from) || !valid_level(to) || to >= from)
      throw Error(Status::InvalidArgument, "schedule posterior needs 0 <= to < from <= " +
                                               std::to_string(config_.num_levels) + ", got from " +
                                               std::to_string(from) + " to " + std::to_string(to));
    return posterior_unchecked(from, to);
  }

  // ᾱ_k/ᾱ_s and 1 − ᾱ_k/ᾱ_s are formed from Σ log1p(−β_i) over the jump (not by dividing
  // ᾱ's), so coefficients stay accurate to a few ulps even when the jump is tiny.
  Posterior posterior_unchecked(int k, int s) const noexcept {
    double log_ratio = 0.0;
    for (int i = s + 1; i <= k; ++i) log_ratio += std::log1p(-betas_[static_cast<size_t>(i)]);
    const double ratio = std::exp(log_ratio), one_minus_ratio = -std::expm1(log_ratio);
    const double as = alpha_bar(s), one_minus_ak = one_minus_alpha_bar(k), one_minus_as = one_minus_alpha_bar(s);
    Posterior p;
    p.c_x0 = std::sqrt(as) * one_minus_ratio / one_minus_ak;
    p.c_xt = std::sqrt(ratio) * one_minus_as / one_minus_ak;
    const double var = one_minus_as / one_minus_ak * one_minus_ratio;
    p.sigma = var > 0.0 ? std::sqrt(var) : 0.0;
    return p;
  }

  // 1 − ᾱ_k without cancellation for small k.
  double one_minus_alpha_bar(int k) const noexcept { return -std::expm1(log_alpha_bar_[static_cast<size_t>(k)]); }

  // x_k = √ᾱ_k x0 + √(1−ᾱ_k) eps, n elements.
  void add_noise(const float* x0, const float* eps, int k, float* out, int n) const noexcept {
    const double a = std::sqrt(alpha_bar(k)), b = std::sqrt(one_minus_alpha_bar(k));
    for (int i = 0; i < n; ++i) out[i] = static_cast<float>(a * x0[i] + b * eps[i]);
  }

  // x̂_0 from an ε prediction at level k (k >= 1), then the configured clip.
  void epsilon_to_x0(const float* xk, const float* eps, int k, float* x0_out, int n) const noexcept {
    const double a = std::sqrt(alpha_bar(k)), b = std::sqrt(one_minus_alpha_bar(k));
    for (int i = 0; i < n; ++i) x0_out[i] = static_cast<float>((xk[i] - b * eps[i]) / a);
    clip(x0_out, n);
  }

  // ε̂ implied by an x̂_0 at level k (k >= 1): (x_k − √ᾱ_k x̂_0)/√(1−ᾱ_k).
  void x0_to_epsilon(const float* xk, const float* x0, int k, float* eps_out, int n) const noexcept {
    const double a = std::sqrt(alpha_bar(k)), b = std::sqrt(one_minus_alpha_bar(k));
    for (int i = 0; i < n; ++i) eps_out[i] = static_cast<float>((xk[i] - a * x0[i]) / b);
  }

  // Clip to ±clip_sample when clip_sample > 0.
  void clip(float* x, int n) const noexcept {
    const double c = config_.clip_sample;
    if (c <= 0.0) return;
    const float cf = static_cast<float>(c);
    for (int i = 0; i < n; ++i) x[i] = x[i] > cf ? cf : (x[i] < -cf ? -cf : x[i]);
  }

  // DDIM (η = 0): x_s = √ᾱ_s x̂_0 + √(1−ᾱ_s) ε̂ with ε̂ implied by (x_k, x̂_0).
  void ddim_step(const float* xk, const float* x0, int k, int s, float* out, int n) const noexcept {
    const double ak = alpha_bar(k), as = alpha_bar(s);
    const double ra = std::sqrt(ak), rb = std::sqrt(one_minus_alpha_bar(k));
    const double sa = std::sqrt(as), sb = std::sqrt(one_minus_alpha_bar(s));
    for (int i = 0; i < n; ++i) {
      const double eps = (xk[i] - ra * x0[i]) / rb;
      out[i] = static_cast<float>(sa * x0[i] + sb * eps);
    }
  }

 private:
  static std::string fmt(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
  }

  ScheduleConfig config_;
  std::vector<double> betas_;      // [N+1], betas_[0] = 0
  std::vector<double> alpha_bar_;      // [N+1]
  std::vector<double> log_alpha_bar_;  // [N+1], Σ log1p(−β_i)
};

}  // namespace hdc
