// The paper's observation-noise injector (sim/obs_noise.h, hdc::sim): per-term uniform scales
// from the core's layout table, seeded and configurable, optional terms never noised, and the
// draws bit for bit those of the injector before it moved out of the core (fixed values below).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "obs_noise.h"

namespace {

std::uint64_t fnv1a(const std::vector<float>& v) {
  std::uint64_t h = 1469598103934665603ull;
  const auto* p = reinterpret_cast<const unsigned char*>(v.data());
  for (std::size_t i = 0; i < v.size() * sizeof(float); ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

}  // namespace

TEST_CASE("observation noise: per-term uniform scales, seeded, configurable", "[obs_noise]") {
  const hdc::ObservationLayout l = hdc::ObservationLayout::make(19, 3);
  const hdc::ObservationNoise noise(l);
  const int n = 4000;
  std::vector<double> max_abs(71, 0.0), sum_sq(71, 0.0);
  hdc::Rng rng(42);
  std::vector<float> o(71);
  for (int t = 0; t < n; ++t) {
    std::fill(o.begin(), o.end(), 0.0f);
    noise.apply(o.data(), rng);
    for (int i = 0; i < 71; ++i) {
      max_abs[static_cast<std::size_t>(i)] = std::max(max_abs[static_cast<std::size_t>(i)], std::abs(double(o[static_cast<std::size_t>(i)])));
      sum_sq[static_cast<std::size_t>(i)] += double(o[static_cast<std::size_t>(i)]) * o[static_cast<std::size_t>(i)];
    }
  }
  auto scale_of = [&](int i) { return i < 19 ? 0.01 : i < 38 ? 0.1 : i < 41 ? 0.5 : i < 44 ? 0.1 : 0.05; };
  for (int i = 0; i < 71; ++i) {
    const double s = scale_of(i);
    INFO("entry " << i);
    CHECK(max_abs[static_cast<std::size_t>(i)] <= s * (1 + 1e-6));
    CHECK(max_abs[static_cast<std::size_t>(i)] > 0.95 * s);
    // Var of U(−s, s) = s²/3; 4000 draws → ±~5 % on the RMS.
    CHECK(std::sqrt(sum_sq[static_cast<std::size_t>(i)] / n) == Approx(s / std::sqrt(3.0)).epsilon(0.06));
  }
  // Same seed, same noise; level 0 adds nothing.
  std::vector<float> a(71, 0.0f), c(71, 0.0f);
  hdc::Rng r1(7), r2(7);
  noise.apply(a.data(), r1);
  noise.apply(c.data(), r2);
  CHECK(a == c);
  hdc::ObservationNoiseScales custom;
  custom.goal = 0.0;
  const hdc::ObservationNoise off(l, custom, 0.0);
  std::vector<float> z(71, 1.0f);
  off.apply(z.data(), r1);
  CHECK(z == std::vector<float>(71, 1.0f));
  custom.dof_vel = -0.1;
  CHECK_THROWS_AS(hdc::ObservationNoise(l, custom), hdc::Error);
}

TEST_CASE("observation noise: the default scales and names are the layout table's", "[obs_noise]") {
  const hdc::ObservationNoiseScales paper;
  REQUIRE(hdc::kObservationNoiseTerms.size() == hdc::kObservationNoiseGroups.size());
  for (std::size_t g = 0; g < hdc::kObservationNoiseGroups.size(); ++g) {
    CHECK(std::string(hdc::kObservationNoiseTerms[g].first) == hdc::kObservationNoiseGroups[g].name);
    CHECK(paper.*(hdc::kObservationNoiseTerms[g].second) == hdc::kObservationNoiseGroups[g].scale);
  }
  CHECK(paper.dof_pos == 0.01);
  CHECK(paper.dof_vel == 0.1);
  CHECK(paper.ang_vel == 0.5);
  CHECK(paper.gravity == 0.1);
  CHECK(paper.goal == 0.05);
}

TEST_CASE("observation noise: the optional terms are never noised", "[obs_noise]") {
  const hdc::ObservationLayout l = hdc::ObservationLayout::make(19, 23, {true, true});
  REQUIRE(l.dim == 271);
  const hdc::ObservationNoise noise(l, {}, 3.0);
  hdc::Rng rng(5);
  std::vector<float> o(271, 0.06f), n = o;
  noise.apply(n.data(), rng);
  CHECK(n[251] == 0.06f);  // the latency: a property of the pipeline, not a sensor reading
  for (int j = 252; j < 271; ++j) CHECK(n[static_cast<std::size_t>(j)] == 0.06f);  // prev_action
  for (int i = 0; i < 251; ++i) CHECK(n[static_cast<std::size_t>(i)] != o[static_cast<std::size_t>(i)]);
}

TEST_CASE("observation noise: the draws are bit for bit the recorded ones", "[obs_noise]") {
  // Recorded with the injector as it was in the core (include/hdc/obs_noise.h, commit 5d82c29):
  // 3 applications to a fixed pattern from hdc::Rng(2024); hash = FNV-1a of the float bytes.
  struct Case {
    int num_bodies;
    hdc::ObservationTerms terms;
    double level;
    std::uint64_t hash;
    double next;  // the generator's next uniform(0, 1): the number of draws is the same
  };
  const Case cases[] = {{3, {}, 1.0, 0x9e03df7deed6bef1ull, 0.34537633463899398},
                        {23, {true, true}, 1.0, 0x591384b4474f0351ull, 0.68817857597962573},
                        {23, {}, 0.5, 0x63b3b01d6ae8d60bull, 0.68817857597962573},
                        {3, {false, true}, 2.0, 0x2f654e2deb300ddfull, 0.34537633463899398}};
  for (const Case& c : cases) {
    const hdc::ObservationLayout l = hdc::ObservationLayout::make(19, c.num_bodies, c.terms);
    const hdc::ObservationNoise noise(l, {}, c.level);
    hdc::Rng rng(2024);
    std::vector<float> o(static_cast<std::size_t>(l.dim));
    for (int i = 0; i < l.dim; ++i) o[static_cast<std::size_t>(i)] = 0.01f * float(i % 17) - 0.05f;
    for (int k = 0; k < 3; ++k) noise.apply(o.data(), rng);
    INFO("bodies " << c.num_bodies << ", dim " << l.dim << ", level " << c.level);
    CHECK(fnv1a(o) == c.hash);
    CHECK(rng.uniform(0, 1) == c.next);
  }
}
