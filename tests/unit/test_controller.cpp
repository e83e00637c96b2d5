// The streaming controller: statuses, state on rejected input, seeding, sharing, allocation.
#include <thread>

#include "../alloc_counter.h"
#include "test_model_util.h"

using namespace hdc_test;

namespace {

std::shared_ptr<const hdc::Model> tiny(const char* name = "tiny_x0") {
  return hdc::Model::load(std::string(HDC_TEST_DATA_DIR "/parity/") + name + ".safetensors");
}

std::vector<float> frame(int n, int t) {
  std::vector<float> v(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) v[i] = std::sin(0.3f * t + i);
  return v;
}

std::vector<float> run(hdc::Controller& c, int ticks, int t0 = 0) {
  std::vector<float> all, a(static_cast<size_t>(c.action_dim()));
  for (int t = t0; t < t0 + ticks; ++t) {
    REQUIRE(c.step(frame(c.obs_dim(), t).data(), a.data()) == hdc::Status::Ok);
    all.insert(all.end(), a.begin(), a.end());
  }
  return all;
}

}  // namespace

TEST_CASE("controller: step before reset is a state error", "[controller]") {
  hdc::Controller c(tiny());
  std::vector<float> a(3);
  CHECK_FALSE(c.primed());
  CHECK(c.step(frame(7, 0).data(), a.data()) == hdc::Status::State);
  CHECK(c.reset(frame(7, 0).data()) == hdc::Status::Ok);
  CHECK(c.primed());
  CHECK(c.step(frame(7, 1).data(), a.data()) == hdc::Status::Ok);
}

TEST_CASE("controller: non-finite observations are rejected with the state unchanged", "[controller]") {
  for (const char* name : {"tiny_x0", "tiny_eps"}) {
    INFO(name);
    const auto m = tiny(name);
    hdc::ControllerParams p;
    p.seed = 9;
    hdc::Controller a(m, p), b(m, p);
    const int od = a.obs_dim();
    REQUIRE(a.reset(frame(od, 0).data()) == hdc::Status::Ok);
    REQUIRE(b.reset(frame(od, 0).data()) == hdc::Status::Ok);
    const auto ra = run(a, 5, 1);
    run(b, 5, 1);
    const std::vector<float> last(ra.end() - a.action_dim(), ra.end());
    std::vector<float> act(static_cast<size_t>(a.action_dim()), 123.0f);
    const std::vector<float> hist(a.history(), a.history() + m->model_config().obs_horizon * od);
    const std::vector<float> buf(a.buffer().actions(), a.buffer().actions() + m->model_config().action_horizon * a.action_dim());
    // NaN, ±Inf, and a finite value whose normalization overflows (a dimension with std < 1).
    int small = -1;
    for (int i = 0; i < od; ++i)
      if (m->dit().obs_std()[i] < 0.9f) small = i;
    REQUIRE(small >= 0);
    for (float badv : {std::nanf(""), INFINITY, -INFINITY, std::numeric_limits<float>::max()}) {
      auto bad = frame(od, 6);
      bad[small] = badv;
      if (m->dit().obs_mean()[small] > 0) bad[small] = -bad[small];
      std::fill(act.begin(), act.end(), 123.0f);
      CHECK(a.step(bad.data(), act.data()) == hdc::Status::NonFinite);
      CHECK(act == last);  // the safe action: the last target returned
      CHECK(a.reset(bad.data()) == hdc::Status::NonFinite);
    }
    CHECK(a.faults().nonfinite_obs == 8);
    CHECK(std::equal(hist.begin(), hist.end(), a.history()));
    CHECK(std::equal(buf.begin(), buf.end(), a.buffer().actions()));
    CHECK(run(a, 10, 6) == run(b, 10, 6));  // and the future is the same as without the bad frames
  }
}

TEST_CASE("controller: seeds, reset re-seeding and deterministic mode", "[controller]") {
  const auto m = tiny();
  hdc::ControllerParams p1, p2;
  p1.seed = 1;
  p2.seed = 2;
  hdc::Controller a(m, p1), b(m, p1), c(m, p2);
  for (hdc::Controller* x : {&a, &b, &c}) REQUIRE(x->reset(frame(7, 0).data()) == hdc::Status::Ok);
  const auto ra = run(a, 20), rb = run(b, 20), rc = run(c, 20);
  CHECK(ra == rb);
  CHECK(ra != rc);
  REQUIRE(a.reset(frame(7, 0).data()) == hdc::Status::Ok);
  CHECK(run(a, 20) == ra);  // reset re-seeds: the same episode again

  hdc::ControllerParams det;
  det.sampling = hdc::Sampling::Deterministic;
  det.seed = 5;
  hdc::ControllerParams det2 = det;
  det2.seed = 6;
  hdc::Controller d1(m, det), d2(m, det2);
  REQUIRE(d1.reset(frame(7, 0).data()) == hdc::Status::Ok);
  REQUIRE(d2.reset(frame(7, 0).data()) == hdc::Status::Ok);
  CHECK(run(d1, 10) == run(d2, 10));  // no noise: the seed does not matter
}

TEST_CASE("controller: the model's inference.sampling is the default, params override it", "[controller]") {
  hdc::HdcConfig cfg = tiny()->config();
  cfg.inference.sampling = hdc::Sampling::Deterministic;
  const auto file = hdc::read_safetensors(HDC_TEST_DATA_DIR "/parity/tiny_x0.safetensors");
  const auto det_model = model_from_bytes(model_bytes(cfg, file.tensors));
  auto run = [](hdc::Controller& c, int n) {
    std::vector<float> a(3), all;
    for (int k = 1; k <= n; ++k) {
      REQUIRE(c.step(frame(7, k).data(), a.data()) == hdc::Status::Ok);
      all.insert(all.end(), a.begin(), a.end());
    }
    return all;
  };
  hdc::ControllerParams p5, p6, p5det;
  p5.seed = 5;
  p6.seed = 6;
  p5det = p5;
  p5det.sampling = hdc::Sampling::Deterministic;
  hdc::Controller d5(det_model, p5), d6(det_model, p6), reference(tiny(), p5det);
  hdc::ControllerParams s5 = p5, s6 = p6;
  s5.sampling = s6.sampling = hdc::Sampling::Stochastic;
  hdc::Controller n5(det_model, s5), n6(det_model, s6);
  for (hdc::Controller* c : {&d5, &d6, &reference, &n5, &n6}) REQUIRE(c->reset(frame(7, 0).data()) == hdc::Status::Ok);
  const auto r5 = run(d5, 10);
  CHECK(r5 == run(d6, 10));         // deterministic from the file: the seed does not matter
  CHECK(r5 == run(reference, 10));  // and the same as asking for it in the params
  CHECK(run(n5, 10) != run(n6, 10));  // the override brings the noise back
}

TEST_CASE("controller: evals_per_tick override and validation", "[controller]") {
  const auto m = tiny("tiny_eps");  // N 8, T_a 2: E in {1, 2, 4}
  CHECK(hdc::Controller(m).evals_per_tick() == 2);
  hdc::ControllerParams p;
  p.evals_per_tick = 4;
  hdc::Controller c(m, p);
  CHECK(c.evals_per_tick() == 4);
  CHECK(c.buffer().levels_per_eval() == 1);
  REQUIRE(c.reset(frame(5, 0).data()) == hdc::Status::Ok);
  for (float v : run(c, 5)) CHECK(std::isfinite(v));
  p.evals_per_tick = 3;
  CHECK_THROWS_AS(hdc::Controller(m, p), hdc::Error);
  p.evals_per_tick = -1;
  CHECK_THROWS_AS(hdc::Controller(m, p), hdc::Error);
  CHECK_THROWS_AS(hdc::Controller(nullptr), hdc::Error);
}

TEST_CASE("controller: step and reset do not allocate", "[controller]") {
  hdc::Controller c(tiny("tiny_eps"));
  const auto f0 = frame(5, 0), f1 = frame(5, 1);
  std::vector<float> a(4);
  auto bad = f1;
  bad[2] = std::nanf("");
  hdc_test::AllocationScope scope;
  bool ok = c.reset(f0.data()) == hdc::Status::Ok;
  for (int t = 0; t < 20; ++t) ok &= c.step(f1.data(), a.data()) == hdc::Status::Ok;
  ok &= c.step(bad.data(), a.data()) == hdc::Status::NonFinite;
  CHECK(scope.count() == 0);
  CHECK(ok);
  CHECK(c.memory_bytes() > 0);
}

TEST_CASE("controller: one model shared by controllers on several threads", "[controller]") {
  const auto m = tiny();
  hdc::ControllerParams p;
  p.seed = 4;
  hdc::Controller ref(m, p);
  REQUIRE(ref.reset(frame(7, 0).data()) == hdc::Status::Ok);
  const auto want = run(ref, 30);
  std::vector<std::vector<float>> got(3);
  std::vector<int> ok(3, 0);
  std::vector<std::thread> threads;
  for (int i = 0; i < 3; ++i)
    threads.emplace_back([&, i] {
      hdc::Controller c(m, p);
      c.reset(frame(7, 0).data());
      std::vector<float> a(3);
      for (int t = 0; t < 30; ++t) {
        ok[i] += c.step(frame(7, t).data(), a.data()) == hdc::Status::Ok;
        got[i].insert(got[i].end(), a.begin(), a.end());
      }
    });
  for (auto& t : threads) t.join();
  for (int i = 0; i < 3; ++i) {
    CHECK(ok[i] == 30);
    CHECK(got[i] == want);
  }
}
