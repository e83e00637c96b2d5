// hdc_controller_step through libhdc.so does no heap allocation on its success path nor on any
// fault path (NaN/Inf obs, NULL obs, NULL action, not primed, out-of-range obs); nor does
// hdc_controller_reset, repeated. Counted with the replaced operator new (tests/alloc_counter),
// which the shared library's allocations also go through.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "../alloc_counter.h"
#include "hdc.h"

TEST_CASE("C API: the counter sees allocations made inside libhdc.so", "[capi][nomalloc]") {
  hdc_model* m = nullptr;
  hdc_test::AllocationScope scope;
  REQUIRE(hdc_model_load(HDC_TEST_DATA_DIR "/parity/tiny_x0.safetensors", &m) == HDC_OK);
  CHECK(scope.count() > 0);  // otherwise the zero below would prove nothing
  hdc_model_free(m);
}

TEST_CASE("C API: hdc_controller_step and reset allocate on no path, fault paths included", "[capi][nomalloc]") {
  hdc_model* m = nullptr;
  REQUIRE(hdc_model_load(HDC_TEST_DATA_DIR "/parity/tiny_x0.safetensors", &m) == HDC_OK);
  hdc_controller* c = nullptr;
  REQUIRE(hdc_controller_create(m, nullptr, &c) == HDC_OK);
  std::vector<float> good(7), nan(7), huge(7, 1e20f), act(3);
  for (int i = 0; i < 7; ++i) good[i] = nan[i] = std::sin(0.5f * i);
  nan[4] = std::nanf("");
  std::vector<hdc_status> got;
  got.reserve(2100);
  {
    hdc_test::AllocationScope scope;
    got.push_back(hdc_controller_step(c, good.data(), act.data()));  // not primed
    got.push_back(hdc_controller_reset(c, nan.data()));
    got.push_back(hdc_controller_reset(c, good.data()));
    for (int t = 0; t < 20; ++t) got.push_back(hdc_controller_step(c, good.data(), act.data()));
    got.push_back(hdc_controller_step(c, nan.data(), act.data()));
    got.push_back(hdc_controller_step(c, huge.data(), act.data()));
    got.push_back(hdc_controller_step(c, nullptr, act.data()));
    got.push_back(hdc_controller_step(c, good.data(), nullptr));
    got.push_back(hdc_controller_step(nullptr, good.data(), act.data()));
    for (int r = 0; r < 2000; ++r) got.push_back(hdc_controller_reset(c, good.data()));
    hdc_controller_faults f;
    got.push_back(hdc_controller_faults_get(c, &f));
    CHECK(scope.count() == 0);
  }
  const std::vector<hdc_status> head = {HDC_E_STATE, HDC_E_NONFINITE, HDC_OK};
  CHECK(std::vector<hdc_status>(got.begin(), got.begin() + 3) == head);
  const std::vector<hdc_status> faults = {HDC_E_NONFINITE, HDC_OK, HDC_E_INVALID_ARGUMENT, HDC_E_INVALID_ARGUMENT,
                                          HDC_E_INVALID_ARGUMENT};
  CHECK(std::vector<hdc_status>(got.begin() + 23, got.begin() + 28) == faults);
  CHECK(std::string(hdc_last_error()).find("hdc_controller_step: controller is NULL") == 0);
  for (float v : act) CHECK(std::isfinite(v));
  hdc_controller_free(c);
  hdc_model_free(m);
}

// Every model kind through the same C calls (docs/design.md, "Baselines"): the kind / sampler /
// calls-per-plan / execute queries, create / reset / step with no allocation on any step (the
// planning ticks included), the denoiser-call totals, and the kind-specific refusals.
TEST_CASE("C API: every model kind runs through hdc_controller_*, queries say which", "[capi][nomalloc][baselines]") {
  struct Kind {
    const char* file;
    const char* kind;
    const char* sampler;
    int32_t calls, execute;
  };
  const Kind kinds[] = {{"tiny_x0", "dit", "streaming", 1, 1},
                        {"tiny_eps", "dit", "streaming", 2, 1},
                        {"tiny_mlp", "mlp", "", 0, 1},
                        {"tiny_ddpm_x0", "dit", "ddpm", 10, 2},
                        {"tiny_ddpm_eps", "dit", "ddpm", 12, 3},
                        {"tiny_ddim", "dit", "ddim", 5, 1}};
  for (const Kind& k : kinds) {
    INFO(k.file);
    hdc_model* m = nullptr;
    REQUIRE(hdc_model_load((std::string(HDC_TEST_DATA_DIR "/parity/") + k.file + ".safetensors").c_str(), &m) == HDC_OK);
    const char* s = nullptr;
    REQUIRE(hdc_model_kind(m, &s) == HDC_OK);
    CHECK(std::string(s) == k.kind);
    REQUIRE(hdc_model_sampler(m, &s) == HDC_OK);
    CHECK(std::string(s) == k.sampler);
    int32_t calls = -1, execute = -1;
    REQUIRE(hdc_model_calls_per_plan(m, &calls) == HDC_OK);
    REQUIRE(hdc_model_execute(m, &execute) == HDC_OK);
    CHECK(calls == k.calls);
    CHECK(execute == k.execute);
    hdc_model_info info;
    REQUIRE(hdc_model_info_get(m, &info) == HDC_OK);
    const bool mlp = std::string(k.kind) == "mlp", streaming = std::string(k.sampler) == "streaming";
    CHECK(info.evals_per_tick == (streaming ? k.calls : 0));
    CHECK((info.num_levels == 0) == mlp);
    CHECK((info.action_horizon == 1) == mlp);

    hdc_controller_params p;
    hdc_controller_default_params(&p);
    if (!streaming) {  // evals_per_tick is the streaming sampler's
      p.evals_per_tick = 1;
      hdc_controller* bad = nullptr;
      CHECK(hdc_controller_create(m, &p, &bad) == HDC_E_INVALID_ARGUMENT);
      CHECK(bad == nullptr);
      CHECK(std::string(hdc_last_error()).find("evals_per_tick") != std::string::npos);
      p.evals_per_tick = 0;
    }
    hdc_controller* c = nullptr;
    REQUIRE(hdc_controller_create(m, &p, &c) == HDC_OK);
    std::vector<float> obs(static_cast<size_t>(info.obs_dim)), act(static_cast<size_t>(info.action_dim));
    std::vector<hdc_status> got;
    got.reserve(64);
    {
      hdc_test::AllocationScope scope;
      for (int t = 0; t <= 12; ++t) {
        for (int i = 0; i < info.obs_dim; ++i) obs[i] = 0.3f * std::sin(0.2f * t + i);
        got.push_back(t == 0 ? hdc_controller_reset(c, obs.data()) : hdc_controller_step(c, obs.data(), act.data()));
      }
      obs[0] = std::nanf("");
      got.push_back(hdc_controller_step(c, obs.data(), act.data()));
      CHECK(scope.count() == 0);
    }
    CHECK(std::vector<hdc_status>(got.begin(), got.begin() + 13) == std::vector<hdc_status>(13, HDC_OK));
    CHECK(got.back() == HDC_E_NONFINITE);
    for (float v : act) CHECK(std::isfinite(v));
    uint64_t total = 0, ticks = 0;
    REQUIRE(hdc_controller_denoiser_calls(c, &total, &ticks) == HDC_OK);
    CHECK(ticks == 12);
    CHECK(total == uint64_t(12 / k.execute * k.calls));
    CHECK(hdc_controller_denoiser_calls(nullptr, &total, &ticks) == HDC_E_INVALID_ARGUMENT);

    // The raw network call is the DiT's.
    std::vector<float> in(4096, 0.1f), out(4096);
    std::vector<int32_t> lv(64, 1);
    CHECK(hdc_model_forward(m, in.data(), in.data(), lv.data(), out.data()) == (mlp ? HDC_E_INVALID_ARGUMENT : HDC_OK));
    hdc_controller_free(c);
    hdc_model_free(m);
  }
  const char* s = "x";
  CHECK(hdc_model_kind(nullptr, &s) == HDC_E_INVALID_ARGUMENT);
  CHECK(s == nullptr);
  int32_t v = 0;
  CHECK(hdc_model_calls_per_plan(nullptr, &v) == HDC_E_INVALID_ARGUMENT);
}
