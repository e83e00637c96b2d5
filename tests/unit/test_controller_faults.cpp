// The controller under faults (docs/reliability.md, "Controller faults"): out-of-range inputs
// are clipped and counted with bounded output, a non-finite network output un-primes the
// controller, every fault path writes the safe action, and none of them allocates.
#include "../alloc_counter.h"
#include "test_model_util.h"

using namespace hdc_test;

namespace {

std::shared_ptr<const hdc::Model> tiny() { return hdc::Model::load(HDC_TEST_DATA_DIR "/parity/tiny_x0.safetensors"); }

std::vector<float> frame(int n, int t) {
  std::vector<float> v(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) v[i] = std::sin(0.3f * t + i);
  return v;
}

}  // namespace

TEST_CASE("controller faults: out-of-range observations are clipped to ±obs_clip std and counted", "[controller][faults]") {
  const auto m = tiny();
  const int od = m->model_config().obs_dim, ad = m->model_config().action_dim;
  const float* mean = m->dit().obs_mean();
  const float* sd = m->dit().obs_std();
  hdc::ControllerParams p;
  p.seed = 3;
  hdc::Controller a(m, p), b(m, p);
  REQUIRE(a.reset(frame(od, 0).data()) == hdc::Status::Ok);
  REQUIRE(b.reset(frame(od, 0).data()) == hdc::Status::Ok);
  std::vector<float> xa(static_cast<size_t>(ad)), xb(xa);
  for (int t = 1; t < 30; ++t) {
    // a sees a 1e6 glitch (and a 100 m goal jump) where b sees exactly the clip boundary.
    auto fa = frame(od, t), fb = fa;
    fa[1] = t % 2 ? 1e6f : -1e6f;
    fb[1] = mean[1] + (t % 2 ? 10.0f : -10.0f) * sd[1];
    fa[od - 1] = fb[od - 1] = fa[od - 1];  // unchanged
    fa[od - 2] = 100.0f + mean[od - 2];
    fb[od - 2] = mean[od - 2] + 10.0f * sd[od - 2];
    REQUIRE(a.step(fa.data(), xa.data()) == hdc::Status::Ok);
    REQUIRE(b.step(fb.data(), xb.data()) == hdc::Status::Ok);
    for (int j = 0; j < ad; ++j) CHECK(xa[j] == Approx(xb[j]).margin(1e-5));
  }
  CHECK(a.faults().clipped_obs == 29);
  CHECK(b.faults().clipped_obs == 0);  // exactly ±10 std is in range
  CHECK(a.faults().nonfinite_obs == 0);
  CHECK_THROWS_AS(hdc::Controller(m, [] { hdc::ControllerParams q; q.obs_clip = 0; return q; }()), hdc::Error);
}

TEST_CASE("controller faults: returned actions stay within act_mean ± action_clip·act_std", "[controller][faults]") {
  // Large random weights: without the clip the network's x0 runs far outside the data range.
  hdc::HdcConfig c = small_config();
  auto t = random_tensors(c.model, 21, 3.0);
  const auto m = model_from_bytes(model_bytes(c, t));
  const float* mean = m->dit().act_mean();
  const float* sd = m->dit().act_std();
  for (float k : {10.0f, 2.0f, 0.5f}) {
    INFO("action_clip " << k);
    hdc::ControllerParams p;
    p.action_clip = k;
    hdc::Controller ctl(m, p);
    std::vector<float> a(3), f(6);
    REQUIRE(ctl.reset(frame(6, 0).data()) == hdc::Status::Ok);
    for (int s = 0; s < 200; ++s) {
      for (int i = 0; i < 6; ++i) f[i] = 1e4f * std::sin(0.7f * s + i);  // wild, finite inputs
      REQUIRE(ctl.step(f.data(), a.data()) == hdc::Status::Ok);
      for (int j = 0; j < 3; ++j) {
        CHECK(std::isfinite(a[j]));
        CHECK(std::abs(a[j] - mean[j]) <= k * sd[j] * (1 + 1e-5f));
      }
    }
    if (k < 1.0f) CHECK(ctl.faults().clipped_actions > 0);
    CHECK(ctl.faults().clipped_obs == 200);
  }
}

TEST_CASE("controller faults: a non-finite network output gives Internal, the safe action, then State until reset", "[controller][faults]") {
  hdc::HdcConfig c = small_config();
  auto t = random_tensors(c.model, 5);
  for (auto& v : t["head.weight"].data) v = v > 0 ? 3e38f : -3e38f;  // finite weights that overflow
  const auto m = model_from_bytes(model_bytes(c, t));
  hdc::Controller ctl(m);
  std::vector<float> a(3, 123.0f);
  REQUIRE(ctl.reset(frame(6, 0).data()) == hdc::Status::Ok);
  CHECK(ctl.step(frame(6, 1).data(), a.data()) == hdc::Status::Internal);
  for (int j = 0; j < 3; ++j) CHECK(a[j] == m->dit().act_mean()[j]);  // nothing returned yet: act_mean
  CHECK(ctl.faults().nonfinite_actions == 1);
  CHECK_FALSE(ctl.primed());
  std::fill(a.begin(), a.end(), 123.0f);
  CHECK(ctl.step(frame(6, 2).data(), a.data()) == hdc::Status::State);
  for (int j = 0; j < 3; ++j) CHECK(a[j] == m->dit().act_mean()[j]);
  CHECK(ctl.faults().not_primed == 1);
  CHECK(ctl.reset(frame(6, 0).data()) == hdc::Status::Ok);
  CHECK(ctl.primed());
}

TEST_CASE("controller faults: every fault path writes the safe action and none allocates", "[controller][faults]") {
  const auto m = tiny();
  hdc::Controller ctl(m);
  const int od = ctl.obs_dim(), ad = ctl.action_dim();
  std::vector<float> a(static_cast<size_t>(ad)), last(a), mean(m->dit().act_mean(), m->dit().act_mean() + ad);
  auto good = frame(od, 1), nan = good, inf = good, huge = good;
  nan[0] = std::nanf("");
  inf[3] = -INFINITY;
  for (auto& v : huge) v = 1e20f;
  std::vector<int> ok;
  ok.reserve(1100);
  std::vector<std::vector<float>> out(8, std::vector<float>(static_cast<size_t>(ad)));
  {
    AllocationScope scope;
    ok.push_back(ctl.step(good.data(), out[0].data()) == hdc::Status::State);
    ok.push_back(ctl.reset(nan.data()) == hdc::Status::NonFinite);
    ok.push_back(ctl.reset(good.data()) == hdc::Status::Ok);
    ok.push_back(ctl.step(inf.data(), out[1].data()) == hdc::Status::NonFinite);
    ok.push_back(ctl.step(good.data(), out[2].data()) == hdc::Status::Ok);
    ok.push_back(ctl.step(huge.data(), out[3].data()) == hdc::Status::Ok);
    ok.push_back(ctl.step(nan.data(), out[4].data()) == hdc::Status::NonFinite);
    for (int r = 0; r < 1000; ++r) ok.push_back(ctl.reset(good.data()) == hdc::Status::Ok);
    ok.push_back(ctl.step(nan.data(), out[5].data()) == hdc::Status::NonFinite);
    CHECK(scope.count() == 0);
  }
  CHECK(std::count(ok.begin(), ok.end(), 0) == 0);
  CHECK(out[0] == mean);    // before the first reset
  CHECK(out[1] == mean);    // right after reset
  CHECK(out[4] == out[3]);  // the last returned action
  CHECK(out[5] == mean);    // after a reset again
  for (const auto& o : out)
    for (float v : o) CHECK(std::isfinite(v));
}
