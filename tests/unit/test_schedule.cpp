// Noise schedule against independent reference values (tests/ref/schedule_reference.py).
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "hdc/rng.h"
#include "hdc/schedule.h"

namespace {

hdc::ScheduleConfig parse_config(std::istringstream& in) {
  std::string sched;
  hdc::ScheduleConfig c;
  in >> sched >> c.num_levels >> c.beta_start >> c.beta_end;
  c.beta_schedule = sched == "linear" ? hdc::BetaSchedule::Linear : hdc::BetaSchedule::SquaredCosCapV2;
  return c;
}

bool rel_close(double got, double want, double tol = 1e-12) {
  if (want == 0.0) return std::abs(got) <= tol;
  return std::abs(got - want) <= tol * std::abs(want);
}

}  // namespace

TEST_CASE("schedule matches the float64 reference table", "[schedule]") {
  std::ifstream f(HDC_TEST_DATA_DIR "/schedule_reference.txt");
  REQUIRE(f.good());
  std::string line;
  int checked = 0, capped = 0;
  while (std::getline(f, line)) {
    std::istringstream in(line);
    std::string kind;
    in >> kind;
    const hdc::ScheduleConfig c = parse_config(in);
    const hdc::NoiseSchedule s(c);
    INFO(line);
    if (kind == "beta") {
      int i;
      double v;
      in >> i >> v;
      CHECK(rel_close(s.beta(i), v, 1e-13));
      if (v == 0.999) ++capped;
    } else if (kind == "alpha_bar") {
      int k;
      double v;
      in >> k >> v;
      CHECK(rel_close(s.alpha_bar(k), v));
    } else if (kind == "posterior") {
      int k, to;
      double c0, ct, sg;
      in >> k >> to >> c0 >> ct >> sg;
      const hdc::Posterior p = s.posterior(k, to);
      CHECK(rel_close(p.c_x0, c0));
      CHECK(rel_close(p.c_xt, ct));
      CHECK(rel_close(p.sigma, sg));
      if (to == 0) {
        CHECK(p.c_x0 == 1.0);
        CHECK(p.c_xt == 0.0);
        CHECK(p.sigma == 0.0);
      }
    } else if (kind == "ddim") {
      int k, to;
      double xk, x0, v;
      in >> k >> to >> xk >> x0 >> v;
      const float xkf = static_cast<float>(xk), x0f = static_cast<float>(x0);
      float out = 0.0f;
      s.ddim_step(&xkf, &x0f, k, to, &out, 1);
      CHECK(std::abs(out - v) <= 1e-6 * std::max(1.0, std::abs(v)));  // float32 output
    } else {
      FAIL("unknown reference line: " << line);
    }
    ++checked;
  }
  CHECK(checked > 250);
  CHECK(capped >= 5);  // the 0.999 cap is exercised by every squaredcos N
}

TEST_CASE("squaredcos_cap_v2 is capped at 0.999 and monotone", "[schedule]") {
  hdc::ScheduleConfig c;
  c.beta_schedule = hdc::BetaSchedule::SquaredCosCapV2;
  for (int n : {1, 2, 8, 16, 64}) {
    c.num_levels = n;
    const hdc::NoiseSchedule s(c);
    CHECK(s.beta(n) == 0.999);
    CHECK(s.alpha_bar(0) == 1.0);
    for (int k = 1; k <= n; ++k) CHECK(s.alpha_bar(k) < s.alpha_bar(k - 1));
  }
}

TEST_CASE("epsilon <-> x0 round trip and clip", "[schedule]") {
  hdc::ScheduleConfig c;
  c.num_levels = 16;
  const hdc::NoiseSchedule s(c);
  hdc::Rng rng(7);
  float x0[32], eps[32], xk[32], x0b[32], epsb[32];
  for (int i = 0; i < 32; ++i) {
    x0[i] = static_cast<float>(rng.normal());
    eps[i] = static_cast<float>(rng.normal());
  }
  for (int k = 1; k <= 16; ++k) {
    s.add_noise(x0, eps, k, xk, 32);
    s.epsilon_to_x0(xk, eps, k, x0b, 32);
    s.x0_to_epsilon(xk, x0, k, epsb, 32);
    for (int i = 0; i < 32; ++i) {
      // float32 round trip; error grows like 1/√ᾱ_k at the noisiest levels.
      const double tol = 1e-5 / std::sqrt(s.alpha_bar(k));
      CHECK(std::abs(x0b[i] - x0[i]) <= tol);
      CHECK(std::abs(epsb[i] - eps[i]) <= 1e-5 / std::sqrt(s.one_minus_alpha_bar(k)));
    }
  }
  hdc::ScheduleConfig cc = c;
  cc.clip_sample = 1.0;
  const hdc::NoiseSchedule sc(cc);
  float v[4] = {-3.0f, -0.5f, 0.5f, 3.0f};
  sc.clip(v, 4);
  CHECK(v[0] == -1.0f);
  CHECK(v[1] == -0.5f);
  CHECK(v[2] == 0.5f);
  CHECK(v[3] == 1.0f);
}

TEST_CASE("forward noising has the right statistics", "[schedule]") {
  hdc::ScheduleConfig c;
  c.num_levels = 16;
  c.beta_schedule = hdc::BetaSchedule::Linear;
  const hdc::NoiseSchedule s(c);
  hdc::Rng rng(123);
  const int n = 200000;
  for (int k : {1, 8, 16}) {
    const float x0 = 0.8f;
    double sum = 0.0, sum2 = 0.0;
    for (int i = 0; i < n; ++i) {
      const float eps = static_cast<float>(rng.normal());
      float xk;
      s.add_noise(&x0, &eps, k, &xk, 1);
      sum += xk;
      sum2 += double(xk) * xk;
    }
    const double mean = sum / n, var = sum2 / n - mean * mean;
    const double want_mean = std::sqrt(s.alpha_bar(k)) * x0, want_var = 1.0 - s.alpha_bar(k);
    // 5 standard errors.
    CHECK(std::abs(mean - want_mean) <= 5.0 * std::sqrt(want_var / n));
    CHECK(std::abs(var - want_var) <= 5.0 * want_var * std::sqrt(2.0 / n));
  }
}

TEST_CASE("posterior step preserves the marginal distribution", "[schedule]") {
  // With x̂_0 = x_0 exact, x_s = c0 x0 + ct x_k + σ z has mean √ᾱ_s x0 and variance 1 − ᾱ_s.
  hdc::ScheduleConfig c;
  c.num_levels = 16;
  const hdc::NoiseSchedule s(c);
  const hdc::Posterior p = s.posterior(12, 8);
  const double var = p.c_xt * p.c_xt * (1 - s.alpha_bar(12)) + p.sigma * p.sigma;
  const double mean = p.c_x0 + p.c_xt * std::sqrt(s.alpha_bar(12));
  CHECK(mean == Approx(std::sqrt(s.alpha_bar(8))).epsilon(1e-12));
  CHECK(var == Approx(1 - s.alpha_bar(8)).epsilon(1e-12));
}

TEST_CASE("invalid schedules are rejected with a message", "[schedule]") {
  hdc::ScheduleConfig c;
  c.beta_schedule = hdc::BetaSchedule::Linear;
  auto rejects = [](hdc::ScheduleConfig cfg, const char* fragment) {
    try {
      hdc::NoiseSchedule s(cfg);
      FAIL("accepted an invalid schedule");
    } catch (const hdc::Error& e) {
      CHECK(e.status() == hdc::Status::InvalidArgument);
      CHECK_THAT(e.what(), Catch::Contains(fragment));
    }
  };
  c.num_levels = 0;
  rejects(c, "num_levels");
  c.num_levels = 16;
  c.beta_start = 0.0;
  rejects(c, "beta_start");
  c.beta_start = 1e-4;
  c.beta_end = 1.0;
  rejects(c, "beta_end");
  c.beta_start = 0.03;
  c.beta_end = 0.02;
  rejects(c, "must not exceed");
  c.beta_start = std::nan("");
  rejects(c, "beta_start");
  c.beta_start = 1e-4;
  c.clip_sample = -1.0;
  rejects(c, "clip_sample");

  c.clip_sample = 0.0;
  const hdc::NoiseSchedule s(c);
  CHECK_THROWS_WITH(s.posterior(17, 3), Catch::Contains("0 <= to < from <= 16"));
  CHECK_THROWS_WITH(s.posterior(3, 3), Catch::Contains("from 3 to 3"));
  CHECK_THROWS_WITH(s.posterior(3, -1), Catch::Contains("to -1"));
}
