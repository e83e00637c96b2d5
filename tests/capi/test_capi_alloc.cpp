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
