// Controller::step, Controller::reset and DiT::forward do not allocate (float32 and INT8 weights; every model kind and
// sampler: streaming, MLP, DDPM, DDIM): zero operator-new calls
// (alloc_counter) and no Eigen heap allocation while Eigen's runtime malloc guard is off.
#include <catch2/catch.hpp>

#include <Eigen/Core>

#include <vector>

#include "../alloc_counter.h"
#include "hdc/controller.h"

namespace {

// Guard off for the scope; restored afterwards even on failure.
struct NoEigenMalloc {
  NoEigenMalloc() { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoEigenMalloc() { Eigen::internal::set_is_malloc_allowed(true); }
};

std::vector<float> frame(int n, float t) {
  std::vector<float> v(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) v[i] = 0.3f * static_cast<float>(i % 5) - 0.4f + 0.01f * t;
  return v;
}

}  // namespace

TEST_CASE("the Eigen malloc guard is live in this binary", "[nomalloc]") {
  NoEigenMalloc guard;
  CHECK_THROWS_AS(Eigen::VectorXf(1000), hdc_test::EigenAssert);
}

TEST_CASE("Controller step/reset and DiT forward never allocate", "[nomalloc]") {
  for (int run = 0; run < 4; ++run) {
    const char* name = run % 2 ? "tiny_eps" : "tiny_x0";
    const bool int8 = run >= 2;
    INFO(name << (int8 ? " INT8" : " float32"));
    hdc::SafetensorsFile file = hdc::read_safetensors(std::string(HDC_TEST_DATA_DIR "/parity/") + name + ".safetensors");
    if (int8) file.tensors = hdc::quantize_int8(hdc::parse_hdc_config(file.metadata.at("hdc.config")).model, file.tensors);
    const auto model = hdc::Model::from_file(file, name);
    CHECK(model->dit().int8_matrices() == (int8 ? model->dit().num_matrices() : 0));
    for (int stochastic = 0; stochastic < 2; ++stochastic) {
      hdc::ControllerParams p;
      p.seed = 3;
      p.sampling = stochastic != 0 ? hdc::Sampling::Stochastic : hdc::Sampling::Deterministic;
      hdc::Controller c(model, p);
      const int od = c.obs_dim();
      std::vector<float> action(static_cast<size_t>(c.action_dim()));
      std::vector<std::vector<float>> frames;
      for (int t = 0; t < 30; ++t) frames.push_back(frame(od, static_cast<float>(t)));
      std::vector<float> bad = frames[0];
      bad[0] = std::numeric_limits<float>::quiet_NaN();
      const auto& dit = model->dit();
      hdc::DiTWorkspace ws(dit);
      const auto& mc = model->model_config();
      std::vector<float> obs(static_cast<size_t>(mc.obs_horizon) * od, 0.2f),
          noisy(static_cast<size_t>(mc.action_horizon) * mc.action_dim, 0.1f), out(noisy.size());
      std::vector<int> levels(static_cast<size_t>(mc.action_horizon), 1);

      hdc_test::AllocationScope scope;
      bool all_ok = true;
      {
        NoEigenMalloc guard;
        all_ok &= c.step(frames[0].data(), action.data()) == hdc::Status::State;
        all_ok &= c.reset(frames[0].data()) == hdc::Status::Ok;
        for (int t = 1; t < 30; ++t) all_ok &= c.step(frames[t].data(), action.data()) == hdc::Status::Ok;
        all_ok &= c.step(bad.data(), action.data()) == hdc::Status::NonFinite;
        all_ok &= c.reset(frames[1].data()) == hdc::Status::Ok;
        dit.forward(obs.data(), noisy.data(), levels.data(), out.data(), ws);
      }
      CHECK(scope.count() == 0);
      CHECK(all_ok);
    }
  }
}

// The baseline kinds (docs/design.md, "Baselines"): the MLP and the ddpm / ddim samplers, float32
// and INT8, stochastic and deterministic, every step of a plan and the planning ticks included.
TEST_CASE("Controller step/reset never allocate for the MLP, DDPM and DDIM kinds", "[nomalloc]") {
  for (const char* name : {"tiny_mlp", "tiny_ddpm_x0", "tiny_ddpm_eps", "tiny_ddim"}) {
    for (int int8 = 0; int8 < 2; ++int8) {
      INFO(name << (int8 ? " INT8" : " float32"));
      hdc::SafetensorsFile file =
          hdc::read_safetensors(std::string(HDC_TEST_DATA_DIR "/parity/") + name + ".safetensors");
      if (int8)
        file.tensors = hdc::quantize_int8(hdc::parse_hdc_config(file.metadata.at("hdc.config")).model, file.tensors);
      const auto model = hdc::Model::from_file(file, name);
      const bool mlp = model->kind() == hdc::ModelKind::Mlp;
      CHECK((mlp ? model->mlp().int8_matrices() : model->dit().int8_matrices()) ==
            (int8 ? (mlp ? model->mlp().num_matrices() : model->dit().num_matrices()) : 0));
      for (int stochastic = 0; stochastic < 2; ++stochastic) {
        hdc::ControllerParams p;
        p.seed = 3;
        p.sampling = stochastic != 0 ? hdc::Sampling::Stochastic : hdc::Sampling::Deterministic;
        hdc::Controller c(model, p);
        const int od = c.obs_dim();
        std::vector<float> action(static_cast<size_t>(c.action_dim()));
        std::vector<std::vector<float>> frames;
        for (int t = 0; t < 30; ++t) frames.push_back(frame(od, static_cast<float>(t)));
        std::vector<float> bad = frames[0];
        bad[0] = std::numeric_limits<float>::quiet_NaN();
        const uint64_t calls_before = c.denoiser_calls();

        hdc_test::AllocationScope scope;
        bool all_ok = true;
        {
          NoEigenMalloc guard;
          all_ok &= c.step(frames[0].data(), action.data()) == hdc::Status::State;
          all_ok &= c.reset(frames[0].data()) == hdc::Status::Ok;
          for (int t = 1; t < 30; ++t) all_ok &= c.step(frames[t].data(), action.data()) == hdc::Status::Ok;
          all_ok &= c.step(bad.data(), action.data()) == hdc::Status::NonFinite;
          all_ok &= c.reset(frames[1].data()) == hdc::Status::Ok;
          all_ok &= c.step(frames[2].data(), action.data()) == hdc::Status::Ok;
        }
        CHECK(scope.count() == 0);
        CHECK(all_ok);
        CHECK((c.denoiser_calls() > calls_before) == !mlp);  // the planning ticks ran inside the scope
      }
    }
  }
}
