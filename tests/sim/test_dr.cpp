// Domain randomization: samples inside the paper's ranges, determinism per seed.
#include <catch2/catch.hpp>

#include <cmath>

#include "domain_randomization.h"
#include "hdc/error.h"

using namespace hdc::sim;

TEST_CASE("dr: eval samples lie in the paper's test ranges", "[dr]") {
  const DrRanges r = DrRanges::eval();
  hdc::Rng rng(7);
  double lat_min = 1, lat_max = 0;
  for (int i = 0; i < 500; ++i) {
    const DrSample s = sample_dr(r, 20, 19, 0.005, rng);
    REQUIRE(s.friction_scale >= 0.6);
    REQUIRE(s.friction_scale < 1.2);
    REQUIRE(s.com_offset.cwiseAbs().maxCoeff() <= 0.1);
    REQUIRE(s.mass_scale.size() == 20);
    REQUIRE(s.mass_scale.minCoeff() >= 0.7);
    REQUIRE(s.mass_scale.maxCoeff() < 1.3);
    REQUIRE(s.kp_scale.size() == 19);
    REQUIRE(s.kp_scale.minCoeff() >= 0.75);
    REQUIRE(s.kp_scale.maxCoeff() < 1.25);
    REQUIRE(s.kd_scale.minCoeff() >= 0.75);
    REQUIRE(s.kd_scale.maxCoeff() < 1.25);
    REQUIRE(s.torque_noise == 0.1);
    REQUIRE(s.latency_s >= 0.03);
    REQUIRE(s.latency_s < 0.09);
    REQUIRE(s.latency_steps >= 6);
    REQUIRE(s.latency_steps <= 18);
    REQUIRE(s.push_interval_s == 0.0);
    lat_min = std::min(lat_min, s.latency_s);
    lat_max = std::max(lat_max, s.latency_s);
  }
  // The whole range is used, not a corner of it.
  CHECK(lat_min < 0.035);
  CHECK(lat_max > 0.085);
}

TEST_CASE("dr: data ranges add pushes and latency from 0 ms", "[dr]") {
  const DrRanges r = DrRanges::data();
  hdc::Rng rng(3);
  double lat_min = 1;
  for (int i = 0; i < 300; ++i) {
    const DrSample s = sample_dr(r, 20, 19, 0.005, rng);
    REQUIRE(s.latency_s >= 0.0);
    REQUIRE(s.latency_s < 0.09);
    REQUIRE(s.push_interval_s == 5.0);
    REQUIRE(s.push_max_vel == 1.0);
    lat_min = std::min(lat_min, s.latency_s);
  }
  CHECK(lat_min < 0.005);
}

TEST_CASE("dr: disabled ranges give the nominal sample, same seed, same sample", "[dr]") {
  hdc::Rng rng(1);
  const DrSample n = sample_dr(DrRanges::none(), 5, 4, 0.005, rng);
  CHECK(n.friction_scale == 1.0);
  CHECK(n.mass_scale == Eigen::VectorXd::Ones(5));
  CHECK(n.latency_steps == 0);
  CHECK(n.torque_noise == 0.0);

  hdc::Rng a(42), b(42), c(43);
  const DrSample sa = sample_dr(DrRanges::eval(), 20, 19, 0.005, a);
  const DrSample sb = sample_dr(DrRanges::eval(), 20, 19, 0.005, b);
  const DrSample sc = sample_dr(DrRanges::eval(), 20, 19, 0.005, c);
  CHECK(sa.friction_scale == sb.friction_scale);
  CHECK(sa.mass_scale == sb.mass_scale);
  CHECK(sa.kd_scale == sb.kd_scale);
  CHECK(sa.latency_steps == sb.latency_steps);
  CHECK(sa.kp_scale != sc.kp_scale);
}

TEST_CASE("dr: the sample's JSON holds every randomized value", "[dr]") {
  hdc::Rng rng(5);
  const DrSample s = sample_dr(DrRanges::eval(), 20, 19, 0.005, rng);
  const nlohmann::json j = dr_sample_json(s);
  const auto near = [](const nlohmann::json& v, double x) { return std::abs(v.get<double>() - x) <= 5e-7; };
  CHECK(near(j["friction_scale"], s.friction_scale));
  REQUIRE(j["com_offset"].size() == 3);
  CHECK(near(j["com_offset"][2], s.com_offset.z()));
  REQUIRE(j["mass_scale"].size() == 20);
  CHECK(near(j["mass_scale"][19], s.mass_scale[19]));
  REQUIRE(j["kp_scale"].size() == 19);
  CHECK(near(j["kp_scale"][3], s.kp_scale[3]));
  REQUIRE(j["kd_scale"].size() == 19);
  CHECK(near(j["kd_scale"][18], s.kd_scale[18]));
  CHECK(near(j["torque_noise"], s.torque_noise));
  CHECK(near(j["latency_s"], s.latency_s));
  CHECK(j["push_interval_s"] == s.push_interval_s);
  CHECK(j.dump().size() < 900);  // six decimals, not 17 digits (~1300 characters)
}

TEST_CASE("dr: --dr-range narrows the named ranges and names a bad item", "[dr]") {
  const DrRanges r = DrRanges::data().with_ranges("gain=0.75:1,latency_ms=40:90,com_offset=0:0.05");
  CHECK(r.gain_lo == 0.75);
  CHECK(r.gain_hi == 1.0);
  CHECK(r.latency_lo_s == Approx(0.04));
  CHECK(r.latency_hi_s == Approx(0.09));
  CHECK(r.com_offset == 0.05);
  CHECK(r.mass_lo == DrRanges::data().mass_lo);         // the rest as it was
  CHECK(r.push_interval_s == DrRanges::data().push_interval_s);
  hdc::Rng rng(9);
  for (int i = 0; i < 200; ++i) {
    const DrSample s = sample_dr(r, 20, 19, 0.005, rng);
    REQUIRE(s.kp_scale.maxCoeff() < 1.0);
    REQUIRE(s.latency_s >= 0.04);
    REQUIRE(s.com_offset.cwiseAbs().maxCoeff() <= 0.05);
  }
  const std::pair<const char*, const char*> bad[] = {
      {"gain=1:0.5", "gain=1:0.5"}, {"stiffness=1:2", "unknown NAME"}, {"gain=0.5", "NAME=LO:HI"},
      {"gain=a:1", "numbers"},      {"gain=0.8:1x", "numbers"},       {"com_offset=0.1:0.2", "LO must be 0"},
      {"gain=0.8:1,", "''"},        {"mass=0:1", "mass scale"}};
  for (const auto& [spec, what] : bad) {
    INFO(spec);
    try {
      (void)DrRanges::data().with_ranges(spec);
      FAIL("accepted");
    } catch (const hdc::Error& e) {
      CHECK_THAT(e.what(), Catch::Contains(what));
    }
  }
}

TEST_CASE("dr: bad ranges and env names are rejected", "[dr]") {
  DrRanges r = DrRanges::eval();
  r.friction_lo = 1.5;  // above hi
  CHECK_THROWS_AS(r.validate(), hdc::Error);
  r = DrRanges::eval();
  r.mass_lo = 0.0;
  CHECK_THROWS_AS(r.validate(), hdc::Error);
  CHECK(parse_env("clean") == Env::Clean);
  CHECK(parse_env("dr") == Env::Dr);
  CHECK(parse_env("dr_noise") == Env::DrNoise);
  CHECK(std::string(env_name(Env::DrNoise)) == "dr_noise");
  CHECK_THROWS_WITH(parse_env("noisy"), Catch::Contains("noisy"));
}

TEST_CASE("dr: --dr-terms keeps only the latency or everything but it, with the same draws", "[dr]") {
  const DrRanges all = DrRanges::eval(), lat = all.with_terms("latency"), rest = all.with_terms("no-latency");
  CHECK_THROWS_WITH(all.with_terms("mass"), Catch::Contains("'mass'"));
  for (uint64_t seed = 1; seed < 20; ++seed) {
    hdc::Rng ra(seed), rl(seed), rr(seed);
    const DrSample a = sample_dr(all, 20, 19, 0.005, ra), l = sample_dr(lat, 20, 19, 0.005, rl),
                   r = sample_dr(rest, 20, 19, 0.005, rr);
    CHECK(l.latency_s == a.latency_s);
    CHECK(l.friction_scale == 1.0);
    CHECK(l.torque_noise == 0.0);
    CHECK(l.mass_scale.isApproxToConstant(1.0));
    CHECK(r.latency_s == 0.0);
    CHECK(r.latency_steps == 0);
    CHECK(r.friction_scale == a.friction_scale);
    CHECK(r.kp_scale == a.kp_scale);
  }
}
