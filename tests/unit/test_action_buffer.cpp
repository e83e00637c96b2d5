// Rolling action buffer (Algorithm 1): bookkeeping, exactness of the last jump, noise
// statistics, determinism, bad configurations, no allocation.
#include <catch2/catch.hpp>

#include <cmath>
#include <tuple>
#include <vector>

#include "../alloc_counter.h"
#include "hdc/action_buffer.h"

namespace {

hdc::NoiseSchedule make_schedule(int n) {
  hdc::ScheduleConfig c;
  c.num_levels = n;
  return hdc::NoiseSchedule(c);
}

}  // namespace

TEST_CASE("buffer levels follow Algorithm 1 for several (N, T_a, E)", "[buffer]") {
  for (auto [n, ta, e] : std::vector<std::tuple<int, int, int>>{
           {16, 4, 1}, {16, 4, 2}, {16, 4, 4}, {8, 8, 1}, {12, 3, 2}, {100, 4, 5}, {4, 1, 4}, {6, 6, 1}}) {
    INFO("N=" << n << " T_a=" << ta << " E=" << e);
    const hdc::NoiseSchedule s = make_schedule(n);
    hdc::ActionBufferConfig c;
    c.action_dim = 3;
    c.action_horizon = ta;
    c.evals_per_tick = e;
    hdc::ActionBuffer b(s, c);
    const int jump = n / (ta * e);
    CHECK(b.levels_per_eval() == jump);
    int calls = 0;
    float action[3];
    for (int tick = 0; tick < 3 * ta + 5; ++tick) {
      for (int i = 0; i < ta; ++i) REQUIRE(b.levels()[i] == (i + 1) * n / ta);
      int eval = 0;
      b.tick(
          [&](const float*, const int* levels, float* pred) {
            for (int i = 0; i < ta; ++i) REQUIRE(levels[i] == (i + 1) * n / ta - eval * jump);
            for (int i = 0; i < ta * 3; ++i) pred[i] = 0.0f;
            ++eval;
            ++calls;
          },
          action);
      CHECK(eval == e);
    }
    CHECK(calls == (3 * ta + 5) * e);
  }
}

TEST_CASE("the executed action is the last x0 prediction for slot 0", "[buffer]") {
  for (auto [ta, e] : std::vector<std::pair<int, int>>{{4, 1}, {4, 2}, {2, 4}}) {
    const hdc::NoiseSchedule s = make_schedule(16);
    hdc::ActionBufferConfig c;
    c.action_dim = 5;
    c.action_horizon = ta;
    c.evals_per_tick = e;
    c.seed = 99;
    hdc::ActionBuffer b(s, c);
    std::vector<float> last_slot0(5);
    int counter = 0;
    auto denoise = [&](const float* noisy, const int*, float* pred) {
      for (int i = 0; i < ta * 5; ++i) pred[i] = 0.1f * noisy[i] + 0.01f * float(counter + i);
      for (int j = 0; j < 5; ++j) last_slot0[j] = pred[j];
      ++counter;
    };
    float action[5];
    for (int tick = 0; tick < 20; ++tick) {
      b.tick(denoise, action);
      for (int j = 0; j < 5; ++j) CHECK(action[j] == last_slot0[j]);
    }
  }
}

TEST_CASE("a constant x0 denoiser makes every action equal to it after a full pass", "[buffer]") {
  const hdc::NoiseSchedule s = make_schedule(16);
  hdc::ActionBufferConfig c;
  c.action_dim = 4;
  c.seed = 5;
  hdc::ActionBuffer b(s, c);
  const float target[4] = {0.5f, -1.0f, 2.0f, 0.0f};
  auto denoise = [&](const float*, const int*, float* pred) {
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) pred[i * 4 + j] = target[j];
  };
  float action[4];
  for (int tick = 0; tick < 8; ++tick) {
    b.tick(denoise, action);
    for (int j = 0; j < 4; ++j) CHECK(action[j] == target[j]);
  }
}

TEST_CASE("epsilon predictions are converted through the schedule", "[buffer]") {
  const hdc::NoiseSchedule s = make_schedule(16);
  hdc::ActionBufferConfig c;
  c.action_dim = 3;
  c.prediction = hdc::Prediction::Epsilon;
  c.seed = 11;
  hdc::ActionBuffer b(s, c);
  const float target[3] = {0.25f, -0.75f, 1.5f};
  // The ε that corresponds to x̂_0 = target at each slot's level.
  auto denoise = [&](const float* noisy, const int* levels, float* pred) {
    for (int i = 0; i < 4; ++i) s.x0_to_epsilon(noisy + 3 * i, target, levels[i], pred + 3 * i, 3);
  };
  float action[3];
  for (int tick = 0; tick < 8; ++tick) {
    b.tick(denoise, action);
    for (int j = 0; j < 3; ++j) CHECK(action[j] == Approx(target[j]).margin(1e-4));
  }
}

TEST_CASE("with an exact x0, slot marginals are N(0, 1 - abar_k)", "[buffer]") {
  const hdc::NoiseSchedule s = make_schedule(16);
  hdc::ActionBufferConfig c;
  c.action_dim = 8;
  c.seed = 2024;
  hdc::ActionBuffer b(s, c);
  auto zero = [](const float*, const int*, float* pred) {
    for (int i = 0; i < 32; ++i) pred[i] = 0.0f;
  };
  float action[8];
  const int ticks = 20000;
  double sum2[4] = {0, 0, 0, 0};
  for (int t = 0; t < ticks; ++t) {
    b.tick(zero, action);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 8; ++j) sum2[i] += double(b.actions()[i * 8 + j]) * b.actions()[i * 8 + j];
  }
  for (int i = 0; i < 4; ++i) {
    const double var = sum2[i] / (ticks * 8.0), want = s.one_minus_alpha_bar(b.levels()[i]);
    INFO("slot " << i << " level " << b.levels()[i]);
    CHECK(std::abs(var - want) <= 0.03 * want + 1e-4);
  }
}

TEST_CASE("the buffer is deterministic for a seed", "[buffer]") {
  const hdc::NoiseSchedule s = make_schedule(16);
  auto run = [&](uint64_t seed, hdc::Primer primer) {
    hdc::ActionBufferConfig c;
    c.action_dim = 6;
    c.seed = seed;
    c.primer = primer;
    hdc::ActionBuffer b(s, c);
    std::vector<float> out;
    float action[6];
    auto denoise = [](const float* noisy, const int*, float* pred) {
      for (int i = 0; i < 24; ++i) pred[i] = 0.3f * noisy[i];
    };
    for (int t = 0; t < 30; ++t) {
      b.tick(denoise, action);
      out.insert(out.end(), action, action + 6);
    }
    return out;
  };
  CHECK(run(1, hdc::Primer::Zero) == run(1, hdc::Primer::Zero));
  CHECK(run(1, hdc::Primer::Noise) == run(1, hdc::Primer::Noise));
  CHECK(run(1, hdc::Primer::Zero) != run(2, hdc::Primer::Zero));
  CHECK(run(1, hdc::Primer::Zero) != run(1, hdc::Primer::Noise));
}

TEST_CASE("primers fill each slot at its level", "[buffer]") {
  const hdc::NoiseSchedule s = make_schedule(16);
  hdc::ActionBufferConfig c;
  c.action_dim = 4000;
  c.seed = 3;
  for (auto primer : {hdc::Primer::Zero, hdc::Primer::Noise}) {
    c.primer = primer;
    hdc::ActionBuffer b(s, c);
    for (int i = 0; i < 4; ++i) {
      double sum2 = 0.0;
      for (int j = 0; j < 4000; ++j) sum2 += double(b.actions()[i * 4000 + j]) * b.actions()[i * 4000 + j];
      const double want = primer == hdc::Primer::Zero ? s.one_minus_alpha_bar(b.levels()[i]) : 1.0;
      CHECK(std::abs(sum2 / 4000 - want) <= 0.1 * want);
    }
  }
  c.sampling = hdc::Sampling::Deterministic;
  hdc::ActionBuffer det(s, c);
  for (int j = 0; j < 4 * 4000; ++j) REQUIRE(det.actions()[j] == 0.0f);
}

TEST_CASE("bad buffer configurations are rejected", "[buffer]") {
  const hdc::NoiseSchedule s = make_schedule(16);
  hdc::ActionBufferConfig c;
  c.action_horizon = 3;
  CHECK_THROWS_WITH(hdc::ActionBuffer(s, c), Catch::Contains("not a multiple of action_horizon"));
  c.action_horizon = 4;
  c.evals_per_tick = 3;
  CHECK_THROWS_WITH(hdc::ActionBuffer(s, c), Catch::Contains("must be >= 1 and divide N/T_a = 4"));
  c.evals_per_tick = 0;
  CHECK_THROWS_WITH(hdc::ActionBuffer(s, c), Catch::Contains("evals_per_tick"));
  c.evals_per_tick = 1;
  c.action_dim = 0;
  CHECK_THROWS_WITH(hdc::ActionBuffer(s, c), Catch::Contains("action_dim"));
  c.action_dim = 19;
  c.action_horizon = 0;
  CHECK_THROWS_WITH(hdc::ActionBuffer(s, c), Catch::Contains("action_horizon"));
}

TEST_CASE("tick and reset do not allocate", "[buffer]") {
  const hdc::NoiseSchedule s = make_schedule(16);
  hdc::ActionBufferConfig c;
  c.evals_per_tick = 2;
  hdc::ActionBuffer b(s, c);
  float action[19];
  auto denoise = [](const float* noisy, const int*, float* pred) {
    for (int i = 0; i < 4 * 19; ++i) pred[i] = noisy[i];
  };
  hdc_test::AllocationScope scope;
  for (int t = 0; t < 100; ++t) b.tick(denoise, action);
  b.reset();
  CHECK(scope.count() == 0);
}
