// hdc-soak (the long-run tool, docs/reliability.md "Long run") for a few simulated seconds:
// the same seed gives the same trajectory hash, another seed another one, no non-finite value
// anywhere, the report has its fields; bad input exits non-zero with one line.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "run_tool.h"

using hdc_test::run_tool;
namespace fs = std::filesystem;

namespace {

nlohmann::json soak(const std::string& policy, uint64_t seed, const std::string& extra = "") {
  const fs::path json = fs::temp_directory_path() / ("hdc_soak_" + std::to_string(::getpid()) + ".json");
  const auto [rc, out] = run_tool("hdc-soak", "--policy " + policy + " --motions " HDC_SOURCE_DIR "/examples/motions" +
                                                  " --minutes 0.05 --seed " + std::to_string(seed) + " --json " +
                                                  json.string() + " " + extra);
  INFO(out);
  REQUIRE(rc == 0);
  std::ifstream f(json);
  nlohmann::json j = nlohmann::json::parse(f);
  fs::remove(json);
  return j;
}

}  // namespace

TEST_CASE("soak: same seed, same trajectory, no NaN/Inf, a report with every figure", "[sim][soak]") {
  const std::string model = HDC_TEST_DATA_DIR "/h1_tiny_3point.safetensors";
  const auto a = soak(model, 7), b = soak(model, 7), c = soak(model, 8);
  CHECK(a["ticks"] == 150);  // 3 simulated seconds at 50 Hz
  CHECK(a["sim_seconds"].get<double>() == Approx(3.0));
  CHECK(a["trajectory_hash"].get<std::string>().size() == 16);
  CHECK(a["trajectory_hash"] == b["trajectory_hash"]);
  CHECK(a["trajectory_hash"] != c["trajectory_hash"]);  // the diffusion noise follows the seed
  CHECK(a["falls"] == b["falls"]);
  for (const char* k : {"state", "obs", "actions"}) CHECK(a["nonfinite"][k] == 0);
  CHECK(a["policy_errors"] == 0);
  CHECK(a["controller_faults"]["nonfinite_obs"] == 0);
  CHECK(a["latency"]["first"]["ticks"].get<int>() + a["latency"]["last"]["ticks"].get<int>() == 150);
  CHECK(a["latency"]["first"]["p99_ms"].get<double>() > 0.0);
  CHECK(a["tracking_mm_per_minute"].size() == 1);
  CHECK(a["rss_mb"]["end"].get<double>() > a["rss_mb"]["start"].get<double>());
  // The oracle in dr: deterministic given the seed too.
  const auto o1 = soak("oracle", 3, "--env dr"), o2 = soak("oracle", 3, "--env dr");
  CHECK(o1["trajectory_hash"] == o2["trajectory_hash"]);
  CHECK(o1["nonfinite"]["obs"].is_null());  // the oracle builds no observation
  CHECK(o1["nonfinite"]["actions"] == 0);
  CHECK(o1["obs_noise_level"] == 0.0);
  // --obs-noise-level as in hdc-eval: dr_noise at level 0 runs exactly dr, at 1 (its default) not.
  const auto d = soak(model, 3, "--env dr"), n0 = soak(model, 3, "--env dr_noise --obs-noise-level 0"),
             n1 = soak(model, 3, "--env dr_noise");
  CHECK(n0["obs_noise_level"] == 0.0);
  CHECK(n1["obs_noise_level"] == 1.0);
  CHECK(n0["trajectory_hash"] == d["trajectory_hash"]);
  CHECK(n1["trajectory_hash"] != d["trajectory_hash"]);
}

TEST_CASE("soak: a failed motion restarts, or with --skip-failed the next one starts", "[sim][soak]") {
  const std::string model = HDC_TEST_DATA_DIR "/h1_tiny_3point.safetensors";  // untrained: it falls
  const auto count_run = [](const nlohmann::json& j) {
    int n = 0;
    for (const auto& [name, e] : j["episodes_per_motion"].items()) n += e.get<long>() > 0 ? 1 : 0;
    return n;
  };
  const auto stay = soak(model, 7), skip = soak(model, 7, "--skip-failed");
  REQUIRE(stay["falls"].get<long>() + stay["lost"].get<long>() >= 2);
  CHECK(stay["skip_failed"] == false);
  CHECK(count_run(stay) == 1);  // the first motion, again and again
  CHECK(skip["skip_failed"] == true);
  CHECK(count_run(skip) >= 2);
  long total = 0;
  for (const auto& [name, e] : skip["episodes_per_motion"].items()) total += e.get<long>();
  CHECK(total == skip["episodes"].get<long>());
}

TEST_CASE("soak: bad input exits non-zero with a one-line reason", "[sim][soak]") {
  const std::pair<std::string, std::string> bad[] = {
      {"--policy oracle", "--motions"},
      {"--policy oracle --motions /nonexistent_dir", "/nonexistent_dir"},
      {"--policy oracle --motion " HDC_SOURCE_DIR "/examples/motions/train_00002_wave.csv --minutes -1", "--minutes"},
      {"--policy oracle --motion " HDC_SOURCE_DIR "/examples/motions/train_00002_wave.csv --minutes x", "--minutes"},
      {"--policy /nonexistent.safetensors --motions " HDC_SOURCE_DIR "/examples/motions", "/nonexistent.safetensors"},
      {"--policy oracle --motions " HDC_SOURCE_DIR "/examples/motions --obs-noise-level 0.5", "--obs-noise-level needs --env dr_noise"},
      {"--policy oracle --motions " HDC_SOURCE_DIR "/examples/motions --env dr_noise --obs-noise-level 11", "--obs-noise-level"},
  };
  for (const auto& [args, needle] : bad) {
    const auto [rc, out] = run_tool("hdc-soak", args);
    INFO(args << "\n" << out);
    CHECK(rc != 0);
    CHECK_THAT(out, Catch::Contains(needle));
    CHECK(std::count(out.begin(), out.end(), '\n') == 1);
  }
}
