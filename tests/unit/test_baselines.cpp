// The baselines beside HDC (docs/design.md, "Baselines"): the MLP model kind and full-sequence
// DDPM / DDIM sampling of a DiT. Parity with the PyTorch reference (tests/data/parity/tiny_mlp,
// tiny_ddpm_x0, tiny_ddpm_eps, tiny_ddim, written by hdc_training.fixtures --set baselines),
// the ChunkSampler against the formulas with a test denoiser, the tick rule, config errors,
// BF16 / INT8 files of the new kinds and the controller's fault rules for them.
#include "test_model_util.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "hdc/chunk_sampler.h"
#include "hdc/mlp.h"

using namespace hdc_test;
using Catch::Matchers::Contains;

namespace {

const std::string kParity = HDC_TEST_DATA_DIR "/parity";

hdc::HdcConfig mlp_config() {
  hdc::HdcConfig c;
  c.model.kind = hdc::ModelKind::Mlp;
  c.model.obs_dim = 6;
  c.model.action_dim = 3;
  c.model.obs_horizon = 2;
  c.model.action_horizon = 1;
  c.model.hidden_dim = 10;
  c.model.n_layers = 2;
  c.model.dropout = 0.1;
  c.json = hdc::to_json(c);
  return c;
}

// The fixture file with its hdc.config changed by `edit` (same tensors).
template <class Edit>
std::shared_ptr<const hdc::Model> fixture_with(const std::string& name, Edit edit, hdc::DType dtype = hdc::DType::F32) {
  hdc::SafetensorsFile f = hdc::read_safetensors(kParity + "/" + name + ".safetensors");
  hdc::HdcConfig c = hdc::parse_hdc_config(f.metadata.at("hdc.config"));
  edit(c);
  return model_from_bytes(model_bytes(c, f.tensors, dtype));
}

std::vector<float> frame(int n, int t) {
  std::vector<float> v(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) v[i] = 0.3f * std::sin(0.2f * t + i);
  return v;
}

// Runs `ticks` steps from a reset; returns the actions and the denoiser calls of each tick.
struct Run {
  std::vector<std::vector<float>> actions;
  std::vector<uint64_t> calls;
};
Run run(hdc::Controller& c, int ticks) {
  Run r;
  REQUIRE(c.reset(frame(c.obs_dim(), 0).data()) == hdc::Status::Ok);
  std::vector<float> a(static_cast<size_t>(c.action_dim()));
  for (int t = 1; t <= ticks; ++t) {
    const uint64_t before = c.denoiser_calls();
    REQUIRE(c.step(frame(c.obs_dim(), t).data(), a.data()) == hdc::Status::Ok);
    r.calls.push_back(c.denoiser_calls() - before);
    r.actions.push_back(a);
  }
  return r;
}

// The parse error of an hdc.config text.
std::string config_error(const std::string& text) {
  try {
    hdc::parse_hdc_config(text);
  } catch (const hdc::Error& e) {
    return e.what();
  }
  return "(accepted)";
}

const char* kMlpModel = R"("model": {"kind": "mlp", "obs_dim": 6, "action_dim": 3, "obs_horizon": 2, "hidden_dim": 8, "n_layers": 2})";
const char* kDitModel = R"("model": {"obs_dim": 6, "action_dim": 3, "obs_horizon": 2, "action_horizon": 4, "d_model": 16,
  "n_heads": 2, "n_enc_layers": 1, "n_dec_layers": 1, "ffn_dim": 16, "prediction": "x0"})";
const char* kSchedule10 = R"("schedule": {"num_levels": 10, "beta_schedule": "linear", "beta_start": 0.0001, "beta_end": 0.02, "clip_sample": 0.0})";

std::string dit_text(const std::string& inference) {
  return std::string("{") + kDitModel + ", " + kSchedule10 + ", \"inference\": " + inference + "}";
}

}  // namespace

// ---------------------------------------------------------------------------------------- MLP

TEST_CASE("mlp: forward parity with PyTorch (every kernel)", "[mlp][parity]") {
  const auto cases = hdc::read_safetensors(kParity + "/tiny_mlp.cases.safetensors");
  const auto& obs = tensor(cases, "obs");
  const auto& out = tensor(cases, "out");
  for (hdc::Kernel k : {hdc::Kernel::Generic, hdc::Kernel::Avx2, hdc::Kernel::Avx512, hdc::Kernel::Auto}) {
    if (!hdc::kernel_supported(k)) continue;
    INFO(hdc::kernel_name(k));
    const auto m = hdc::Model::load(kParity + "/tiny_mlp.safetensors", k);
    REQUIRE(m->kind() == hdc::ModelKind::Mlp);
    REQUIRE_FALSE(m->has_dit());
    const auto& c = m->model_config();
    const int64_t B = obs.shape.at(0), no = int64_t(c.obs_horizon) * c.obs_dim;
    REQUIRE(out.numel() == B * c.action_dim);
    hdc::MlpWorkspace ws(m->mlp());
    std::vector<float> y(static_cast<size_t>(c.action_dim));
    double err = 0.0;
    for (int64_t b = 0; b < B; ++b) {
      m->mlp().forward(&obs.data[b * no], y.data(), ws);
      for (int j = 0; j < c.action_dim; ++j) err = std::max(err, double(std::abs(y[j] - out.data[b * c.action_dim + j])));
    }
    CHECK(err <= 1e-5);
  }
}

TEST_CASE("mlp: controller parity with MLPPolicy, no denoiser calls", "[mlp][parity]") {
  int ticks = 0;
  CHECK(stream_parity(kParity, "tiny_mlp", &ticks) <= 1e-5);
  CHECK(ticks == 50);
  const auto m = hdc::Model::load(kParity + "/tiny_mlp.safetensors");
  CHECK(m->calls_per_plan() == 0);
  CHECK(m->execute() == 1);
  hdc::Controller c(m);
  const Run r = run(c, 5);
  CHECK(c.denoiser_calls() == 0);
  CHECK(c.ticks() == 5);
  CHECK(c.calls_per_plan() == 0);
  CHECK(c.evals_per_tick() == 0);
  CHECK_FALSE(c.has_buffer());
  CHECK(c.chunk_sampler() == nullptr);
  CHECK(c.memory_bytes() > 0);
  CHECK(m->memory_bytes() >= m->mlp().weight_bytes());
}

TEST_CASE("mlp: the model tensors and their shapes", "[mlp]") {
  const auto c = mlp_config();
  const auto specs = hdc::expected_tensors(c.model);
  REQUIRE(specs.size() == 6 + 4);
  CHECK(specs[0].name == "layers.0.weight");
  CHECK(specs[0].shape == std::vector<int64_t>{10, 12});  // [hidden, T_o*obs_dim]
  CHECK(specs[2].shape == std::vector<int64_t>{10, 10});
  CHECK(specs[4].name == "layers.2.weight");
  CHECK(specs[4].shape == std::vector<int64_t>{3, 10});
  CHECK(specs[9].name == "norm.act_std");
  const auto m = model_from_bytes(model_bytes(c, random_tensors(c.model, 5)));
  CHECK(m->num_params() == 10 * 12 + 10 + 10 * 10 + 10 + 3 * 10 + 3);
  CHECK(m->mlp().num_matrices() == 3);
  // to_json / parse round trip
  const auto back = hdc::parse_hdc_config(hdc::to_json(c));
  CHECK(back.model.kind == hdc::ModelKind::Mlp);
  CHECK(back.model.hidden_dim == 10);
  CHECK(back.model.n_layers == 2);
  CHECK(back.model.dropout == 0.1);
}

TEST_CASE("mlp: missing, misshapen and unexpected tensors are named", "[mlp]") {
  const auto c = mlp_config();
  auto t = random_tensors(c.model, 6);
  t.erase("layers.1.bias");
  CHECK_THROWS_WITH(model_from_bytes(model_bytes(c, t)), Contains("missing tensor \"layers.1.bias\""));
  t = random_tensors(c.model, 6);
  t["layers.0.weight"].shape = {12, 10};
  CHECK_THROWS_WITH(model_from_bytes(model_bytes(c, t)), Contains("\"layers.0.weight\" has shape [12, 10]") &&
                                                             Contains("kind mlp"));
  t = random_tensors(c.model, 6);
  t["layers.3.weight"] = t["layers.1.weight"];
  CHECK_THROWS_WITH(model_from_bytes(model_bytes(c, t)), Contains("unexpected tensor \"layers.3.weight\""));
}

TEST_CASE("mlp: config errors name the field", "[mlp][config]") {
  const std::string ok = std::string("{") + kMlpModel + "}";
  CHECK(hdc::parse_hdc_config(ok).model.kind == hdc::ModelKind::Mlp);  // inference absent
  CHECK(hdc::parse_hdc_config(std::string("{") + kMlpModel + ", \"inference\": {}}").model.n_layers == 2);
  CHECK_THAT(config_error(std::string("{") + kMlpModel + ", " + kSchedule10 + "}"),
             Contains("\"schedule\" is not allowed for model.kind \"mlp\""));
  CHECK_THAT(config_error(std::string("{") + kMlpModel + ", \"inference\": {\"evals_per_tick\": 1}}"),
             Contains("inference.evals_per_tick"));
  CHECK_THAT(config_error(R"({"model": {"kind": "foo", "obs_dim": 6}})"),
             Contains("model.kind must be \"dit\" or \"mlp\", got \"foo\""));
  CHECK_THAT(config_error(R"({"model": {"kind": "mlp", "obs_dim": 6, "action_dim": 3, "obs_horizon": 2, "hidden_dim": 8,
                          "n_layers": 2, "d_model": 4}})"),
             Contains("unknown key \"model.d_model\""));
  CHECK_THAT(config_error(R"({"model": {"kind": "mlp", "obs_dim": 6, "action_dim": 3, "obs_horizon": 2, "n_layers": 2}})"),
             Contains("missing key \"model.hidden_dim\""));
  CHECK_THAT(config_error(R"({"model": {"kind": "mlp", "obs_dim": 6, "action_dim": 3, "obs_horizon": 2, "hidden_dim": 8,
                          "n_layers": 0}})"),
             Contains("model.n_layers"));
  CHECK_THAT(config_error(R"({"model": {"kind": "mlp", "obs_dim": 6, "action_dim": 3, "obs_horizon": 2, "hidden_dim": 8,
                          "n_layers": 2, "dropout": 1.0}})"),
             Contains("model.dropout"));
  // A DiT may say kind "dit"; the default when absent.
  std::string dit = dit_text(R"({"sampler": "ddpm", "steps": 10, "execute": 4})");
  dit = std::string("{\"model\": {\"kind\": \"dit\", ") + dit.substr(dit.find("\"obs_dim\""));
  CHECK(hdc::parse_hdc_config(dit).model.kind == hdc::ModelKind::DiT);
}

TEST_CASE("mlp: BF16 and INT8 files work", "[mlp]") {
  const hdc::SafetensorsFile f = hdc::read_safetensors(kParity + "/tiny_mlp.safetensors");
  const hdc::HdcConfig c = hdc::parse_hdc_config(f.metadata.at("hdc.config"));
  const auto f32 = hdc::Model::load(kParity + "/tiny_mlp.safetensors");
  const auto bf16 = model_from_bytes(model_bytes(c, f.tensors, hdc::DType::BF16));
  const auto i8 = model_from_bytes(hdc::serialize_safetensors(hdc::quantize_int8(c.model, f.tensors),
                                                              {{"hdc.config", hdc::to_json(c)}}));
  CHECK(bf16->mlp().bf16_matrices() == 3);
  CHECK(i8->mlp().int8_matrices() == 3);
  CHECK(i8->mlp().forward_bytes() < f32->mlp().forward_bytes());
  std::vector<float> obs(static_cast<size_t>(c.model.obs_horizon * c.model.obs_dim));
  for (size_t i = 0; i < obs.size(); ++i) obs[i] = 0.5f * std::sin(float(i));
  std::vector<float> a(3), b(3), q(3);
  hdc::MlpWorkspace w1(f32->mlp()), w2(bf16->mlp()), w3(i8->mlp());
  f32->mlp().forward(obs.data(), a.data(), w1);
  bf16->mlp().forward(obs.data(), b.data(), w2);
  i8->mlp().forward(obs.data(), q.data(), w3);
  for (int j = 0; j < 3; ++j) {
    CHECK(std::abs(a[j] - b[j]) < 0.05 * (1 + std::abs(a[j])));
    CHECK(std::abs(a[j] - q[j]) < 0.05 * (1 + std::abs(a[j])));
  }
  // The generic kernel gives the same BF16 result (the kernels agree).
  const auto bf16g = model_from_bytes(model_bytes(c, f.tensors, hdc::DType::BF16), hdc::Kernel::Generic);
  hdc::MlpWorkspace w4(bf16g->mlp());
  std::vector<float> g(3);
  bf16g->mlp().forward(obs.data(), g.data(), w4);
  for (int j = 0; j < 3; ++j) CHECK(std::abs(g[j] - b[j]) <= 1e-5);
}

TEST_CASE("mlp: controller faults and clipping are the DiT's", "[mlp][controller]") {
  const auto m = hdc::Model::load(kParity + "/tiny_mlp.safetensors");
  hdc::ControllerParams p;
  p.evals_per_tick = 1;
  CHECK_THROWS_WITH(hdc::Controller(m, p), Contains("evals_per_tick is for streaming models only"));
  hdc::Controller c(m);
  const int od = c.obs_dim(), ad = c.action_dim();
  std::vector<float> a(static_cast<size_t>(ad));
  CHECK(c.step(frame(od, 0).data(), a.data()) == hdc::Status::State);
  for (int j = 0; j < ad; ++j) CHECK(a[j] == m->act_mean()[j]);
  REQUIRE(c.reset(frame(od, 0).data()) == hdc::Status::Ok);
  auto bad = frame(od, 1);
  bad[2] = NAN;
  CHECK(c.step(bad.data(), a.data()) == hdc::Status::NonFinite);
  CHECK(c.faults().nonfinite_obs == 1);
  // The rejected frame changed nothing: the next steps equal a fresh controller's.
  hdc::Controller fresh(m);
  const Run want = run(fresh, 3);
  for (int t = 1; t <= 3; ++t) {
    REQUIRE(c.step(frame(od, t).data(), a.data()) == hdc::Status::Ok);
    CHECK(a == want.actions[t - 1]);
  }
  auto huge = frame(od, 4);
  huge[0] = 1e30f;
  CHECK(c.step(huge.data(), a.data()) == hdc::Status::Ok);
  CHECK(c.faults().clipped_obs == 1);
}

// ------------------------------------------------------------------------- DDPM / DDIM parity

TEST_CASE("ddpm: forward and deterministic sampling parity with ChunkPolicy", "[ddpm][parity]") {
  for (const char* name : {"tiny_ddpm_x0", "tiny_ddpm_eps"}) {
    INFO(name);
    CHECK(forward_parity(kParity, name, hdc::Kernel::Generic) <= 1e-5);
    CHECK(forward_parity(kParity, name, hdc::Kernel::Auto) <= 1e-5);
    int ticks = 0;
    CHECK(stream_parity(kParity, name, &ticks) <= 1e-5);
    CHECK(ticks == 50);
    const auto m = hdc::Model::load(kParity + "/" + name + ".safetensors");
    CHECK(m->sampler() == hdc::Sampler::Ddpm);
    CHECK(m->calls_per_plan() == m->schedule().num_levels());
  }
}

TEST_CASE("ddim: forward and deterministic sampling parity with ChunkPolicy", "[ddim][parity]") {
  CHECK(forward_parity(kParity, "tiny_ddim", hdc::Kernel::Auto) <= 1e-5);
  int ticks = 0;
  CHECK(stream_parity(kParity, "tiny_ddim", &ticks) <= 1e-5);
  const auto m = hdc::Model::load(kParity + "/tiny_ddim.safetensors");
  CHECK(m->sampler() == hdc::Sampler::Ddim);
  CHECK(m->config().inference.sampling == hdc::Sampling::Deterministic);
  CHECK(m->calls_per_plan() == 5);
  CHECK(m->execute() == 1);
}

// Stochastic sampling: ChunkPolicy(hdc_seed = 7) draws from hdc::Rng's stream in the runtime's
// order, so a controller with seed 7 reproduces stream_actions_stochastic.
TEST_CASE("ddpm/ddim: stochastic sampling parity with ChunkPolicy (hdc::Rng stream)", "[ddpm][ddim][parity]") {
  for (const char* name : {"tiny_ddpm_x0", "tiny_ddpm_eps", "tiny_ddim"}) {
    INFO(name);
    const auto model = hdc::Model::load(kParity + "/" + name + ".safetensors");
    const auto cases = hdc::read_safetensors(kParity + "/" + name + ".cases.safetensors");
    const auto& obs = tensor(cases, "stream_obs");
    const auto& act = tensor(cases, "stream_actions_stochastic");
    const auto& det = tensor(cases, "stream_actions");
    hdc::ControllerParams p;
    p.seed = 7;
    p.sampling = hdc::Sampling::Stochastic;
    hdc::Controller c(model, p);
    const int od = c.obs_dim(), ad = c.action_dim(), ticks = static_cast<int>(act.shape.at(0));
    std::vector<float> a(static_cast<size_t>(ad));
    double err = 0.0, from_det = 0.0;
    for (int episode = 0; episode < 2; ++episode) {  // reset re-seeds: the second episode repeats the first
      REQUIRE(c.reset(&obs.data[0]) == hdc::Status::Ok);
      for (int t = 0; t < ticks; ++t) {
        REQUIRE(c.step(&obs.data[static_cast<size_t>(t + 1) * od], a.data()) == hdc::Status::Ok);
        for (int j = 0; j < ad; ++j) {
          err = std::max(err, double(std::abs(a[j] - act.data[size_t(t) * ad + j])));
          from_det = std::max(from_det, double(std::abs(a[j] - det.data[size_t(t) * ad + j])));
        }
      }
    }
    CHECK(err <= 1e-5);
    CHECK(from_det > 1e-3);  // the noise matters: this is not the deterministic stream
  }
}

// ------------------------------------------------------------- ChunkSampler against formulas

namespace {

// A network-free denoiser: pred = 0.6 x + 0.05 k + 0.01 j (j the flat index), recorded.
struct TestDenoiser {
  int calls = 0;
  std::vector<int> levels;
  std::vector<std::vector<float>> inputs;
  int n = 0;
  void operator()(const float* x, const int* lv, float* pred) {
    ++calls;
    levels.push_back(lv[0]);
    inputs.emplace_back(x, x + n);
    for (int i = 0; i < n; ++i) pred[i] = static_cast<float>(0.6 * x[i] + 0.05 * lv[0] + 0.01 * i);
  }
};

// The plan by the spec's formulas, independently of ChunkSampler's code.
std::vector<float> reference_plan(const hdc::NoiseSchedule& sch, hdc::Sampler sampler, int steps, hdc::Prediction pred,
                                  bool stochastic, uint64_t seed, int n) {
  hdc::Rng rng(seed);
  std::vector<float> x(static_cast<size_t>(n), 0.0f), p(x.size()), x0(x.size());
  if (stochastic)
    for (auto& v : x) v = static_cast<float>(rng.normal());
  const int N = sch.num_levels(), J = N / steps;
  for (int k = N; k > 0; k -= J) {
    const int s = k - J;
    for (int i = 0; i < n; ++i) p[i] = static_cast<float>(0.6 * x[i] + 0.05 * k + 0.01 * i);
    const double ra = std::sqrt(sch.alpha_bar(k)), rb = std::sqrt(sch.one_minus_alpha_bar(k));
    const float c = static_cast<float>(sch.config().clip_sample);
    for (int i = 0; i < n; ++i) {
      float v = pred == hdc::Prediction::Epsilon ? static_cast<float>((x[i] - rb * p[i]) / ra) : p[i];
      if (c > 0) v = std::min(std::max(v, -c), c);
      x0[i] = v;
    }
    if (sampler == hdc::Sampler::Ddpm) {
      const hdc::Posterior q = sch.posterior(k, s);
      for (int i = 0; i < n; ++i) {
        double v = q.c_x0 * x0[i] + q.c_xt * x[i];
        if (stochastic && s > 0 && q.sigma > 0) v += q.sigma * rng.normal();
        x[i] = static_cast<float>(v);
      }
    } else {
      const double sa = std::sqrt(sch.alpha_bar(s)), sb = std::sqrt(sch.one_minus_alpha_bar(s));
      for (int i = 0; i < n; ++i) {
        const double eps = (x[i] - ra * x0[i]) / rb;
        x[i] = s == 0 ? x0[i] : static_cast<float>(sa * x0[i] + sb * eps);
      }
    }
  }
  return x;
}

}  // namespace

TEST_CASE("ddpm/ddim: ChunkSampler's plan is the formulas (test denoiser)", "[ddpm][ddim][chunk]") {
  hdc::ScheduleConfig sc;
  sc.num_levels = 12;
  sc.beta_schedule = hdc::BetaSchedule::Linear;
  for (double clip : {0.0, 0.5}) {
    sc.clip_sample = clip;
    const hdc::NoiseSchedule sch(sc);
    // ddpm with steps < N: the posterior between strided levels k -> k - N/steps.
    for (auto [sampler, steps] : {std::pair{hdc::Sampler::Ddpm, 12}, {hdc::Sampler::Ddpm, 4}, {hdc::Sampler::Ddpm, 3},
                                  {hdc::Sampler::Ddim, 4}, {hdc::Sampler::Ddim, 1}, {hdc::Sampler::Ddim, 12}}) {
      for (auto pred : {hdc::Prediction::X0, hdc::Prediction::Epsilon}) {
        for (bool stochastic : {false, true}) {
          INFO(hdc::sampler_name(sampler) << " steps " << steps << " " << hdc::prediction_name(pred) << " clip " << clip
                                          << (stochastic ? " stochastic" : " deterministic"));
          hdc::ChunkSamplerConfig cfg;
          cfg.action_dim = 3;
          cfg.action_horizon = 4;
          cfg.sampler = sampler;
          cfg.steps = steps;
          cfg.execute = 4;
          cfg.prediction = pred;
          cfg.seed = 17;
          cfg.sampling = stochastic ? hdc::Sampling::Stochastic : hdc::Sampling::Deterministic;
          hdc::ChunkSampler s(sch, cfg);
          TestDenoiser d;
          d.n = 12;
          REQUIRE(s.needs_plan());
          s.plan(d);
          CHECK(d.calls == steps);
          std::vector<int> want_levels;
          for (int k = 12; k > 0; k -= 12 / steps) want_levels.push_back(k);
          CHECK(d.levels == want_levels);
          if (!stochastic) CHECK(d.inputs[0] == std::vector<float>(12, 0.0f));  // x_N = 0
          const auto want = reference_plan(sch, sampler, steps, pred, stochastic, 17, 12);
          for (int i = 0; i < 12; ++i) CHECK(s.plan_actions()[i] == want[i]);  // bit for bit
        }
      }
    }
  }
}

TEST_CASE("ddpm/ddim: a constant x0 prediction is the plan exactly", "[ddpm][ddim][chunk]") {
  hdc::ScheduleConfig sc;
  sc.num_levels = 10;
  const hdc::NoiseSchedule sch(sc);
  for (auto [sampler, steps] : {std::pair{hdc::Sampler::Ddpm, 10}, {hdc::Sampler::Ddim, 5}}) {
    hdc::ChunkSamplerConfig cfg;
    cfg.action_dim = 2;
    cfg.action_horizon = 3;
    cfg.sampler = sampler;
    cfg.steps = steps;
    cfg.execute = 3;
    hdc::ChunkSampler s(sch, cfg);
    s.plan([](const float*, const int*, float* pred) {
      for (int i = 0; i < 6; ++i) pred[i] = 0.25f * i - 0.5f;
    });
    for (int i = 0; i < 6; ++i) CHECK(std::abs(s.plan_actions()[i] - (0.25f * i - 0.5f)) <= 1e-6);
  }
}

TEST_CASE("ddpm/ddim: the tick rule of ChunkSampler", "[ddpm][ddim][chunk]") {
  hdc::ScheduleConfig sc;
  sc.num_levels = 8;
  const hdc::NoiseSchedule sch(sc);
  for (int execute : {1, 2, 4}) {
    INFO("execute " << execute);
    hdc::ChunkSamplerConfig cfg;
    cfg.action_dim = 2;
    cfg.action_horizon = 4;
    cfg.sampler = hdc::Sampler::Ddim;
    cfg.steps = 2;
    cfg.execute = execute;
    hdc::ChunkSampler s(sch, cfg);
    int plans = 0;
    float a[2];
    for (int t = 0; t < 8; ++t) {
      if (s.needs_plan()) {
        s.plan([&](const float*, const int*, float* pred) {
          for (int i = 0; i < 8; ++i) pred[i] = static_cast<float>(i + 100 * plans);
        });
        ++plans;
      }
      s.next(a);
      const int used = t % execute;  // the plan's action handed out this tick
      CHECK(a[0] == Approx(2 * used + 100 * (plans - 1)).margin(1e-4));
    }
    CHECK(plans == 8 / execute);
    s.reset();
    CHECK(s.needs_plan());
  }
}

// ---------------------------------------------------------------- controller: tick rule etc.

TEST_CASE("ddpm/ddim: the controller plans every `execute` ticks", "[ddpm][ddim][controller]") {
  for (const char* name : {"tiny_ddpm_x0", "tiny_ddim"}) {
    for (int execute : {1, 2, 4}) {
      INFO(name << " execute " << execute);
      const auto m = fixture_with(name, [&](hdc::HdcConfig& c) { c.inference.execute = execute; });
      const int steps = m->config().inference.steps;
      hdc::Controller c(m);
      CHECK(c.calls_per_plan() == steps);
      REQUIRE(c.chunk_sampler() != nullptr);
      const Run r = run(c, 12);
      for (int t = 0; t < 12; ++t) CHECK(r.calls[t] == (t % execute == 0 ? uint64_t(steps) : 0u));
      CHECK(c.denoiser_calls() == uint64_t(12 / execute * steps));
      // reset drops the plan: the first step after it plans again
      std::vector<float> a(static_cast<size_t>(c.action_dim()));
      REQUIRE(c.reset(frame(c.obs_dim(), 0).data()) == hdc::Status::Ok);
      const uint64_t before = c.denoiser_calls();
      REQUIRE(c.step(frame(c.obs_dim(), 1).data(), a.data()) == hdc::Status::Ok);
      CHECK(c.denoiser_calls() - before == uint64_t(steps));
      CHECK(a == r.actions[0]);  // same seed, same history: the same first action
    }
  }
}

TEST_CASE("ddpm: stochastic sampling is seeded and reset re-seeds", "[ddpm][controller]") {
  const auto m = hdc::Model::load(kParity + "/tiny_ddpm_x0.safetensors");
  REQUIRE(m->config().inference.sampling == hdc::Sampling::Stochastic);
  hdc::ControllerParams p;
  p.seed = 5;
  hdc::Controller a(m, p), b(m, p);
  const Run ra = run(a, 6), rb = run(b, 6), ra2 = run(a, 6);
  CHECK(ra.actions == rb.actions);
  CHECK(ra.actions == ra2.actions);
  p.seed = 6;
  hdc::Controller c(m, p);
  CHECK(run(c, 6).actions != ra.actions);
  p.seed = 5;
  p.sampling = hdc::Sampling::Deterministic;
  hdc::Controller d(m, p);
  CHECK(run(d, 6).actions != ra.actions);
}

TEST_CASE("ddpm/ddim: controller faults and evals_per_tick", "[ddpm][ddim][controller]") {
  const auto m = hdc::Model::load(kParity + "/tiny_ddpm_eps.safetensors");
  hdc::ControllerParams p;
  p.evals_per_tick = 2;
  CHECK_THROWS_WITH(hdc::Controller(m, p), Contains("evals_per_tick is for streaming models only") && Contains("ddpm"));
  hdc::Controller c(m);
  const int od = c.obs_dim();
  std::vector<float> a(static_cast<size_t>(c.action_dim()));
  CHECK(c.step(frame(od, 0).data(), a.data()) == hdc::Status::State);
  hdc::Controller fresh(m);
  const Run want = run(fresh, 5);
  REQUIRE(c.reset(frame(od, 0).data()) == hdc::Status::Ok);
  auto bad = frame(od, 1);
  bad[0] = INFINITY;
  for (int t = 1; t <= 5; ++t) {
    if (t == 2) {  // mid-plan: a rejected frame neither uses a plan action nor re-plans
      const uint64_t before = c.denoiser_calls();
      CHECK(c.step(bad.data(), a.data()) == hdc::Status::NonFinite);
      CHECK(a == want.actions[0]);  // the safe action: the last one returned
      CHECK(c.denoiser_calls() == before);
    }
    REQUIRE(c.step(frame(od, t).data(), a.data()) == hdc::Status::Ok);
    CHECK(a == want.actions[t - 1]);
  }
  CHECK(c.faults().nonfinite_obs == 1);
  // Actions are clipped to act_mean ± action_clip·act_std like the DiT's.
  hdc::ControllerParams tight;
  tight.action_clip = 1e-3f;
  hdc::Controller t(m, tight);
  run(t, 4);
  CHECK(t.faults().clipped_actions > 0);
}

// ------------------------------------------------------------------------- config errors

TEST_CASE("ddpm/ddim: config errors name the field", "[ddpm][ddim][config]") {
  const auto ddpm = hdc::parse_hdc_config(dit_text(R"({"sampler": "ddpm", "steps": 10, "execute": 4})"));
  CHECK(ddpm.inference.sampler == hdc::Sampler::Ddpm);
  CHECK(ddpm.inference.sampling == hdc::Sampling::Stochastic);
  CHECK(ddpm.calls_per_plan() == 10);
  CHECK(ddpm.execute() == 4);
  CHECK(hdc::parse_hdc_config(hdc::to_json(ddpm)).inference.execute == 4);  // N % T_a != 0 is fine here
  CHECK(hdc::parse_hdc_config(dit_text(R"({"sampler": "ddim", "steps": 5, "execute": 1, "sampling": "deterministic"})"))
            .inference.sampling == hdc::Sampling::Deterministic);
  CHECK_THAT(config_error(dit_text(R"({"sampler": "ddim", "steps": 3, "execute": 4})")),
             Contains("inference.steps = 3") && Contains("divide"));
  CHECK_THAT(config_error(dit_text(R"({"sampler": "ddim", "steps": 0, "execute": 4})")), Contains("inference.steps"));
  // ddpm strides the levels as ddim does: 5 of N = 10 is fine, 3 is not.
  CHECK(hdc::parse_hdc_config(dit_text(R"({"sampler": "ddpm", "steps": 5, "execute": 4})")).calls_per_plan() == 5);
  CHECK_THAT(config_error(dit_text(R"({"sampler": "ddpm", "steps": 3, "execute": 4})")),
             Contains("inference.steps = 3") && Contains("divide schedule.num_levels = 10") && Contains("ddpm"));
  CHECK_THAT(config_error(dit_text(R"({"sampler": "ddpm", "steps": 10, "execute": 0})")),
             Contains("inference.execute = 0"));
  CHECK_THAT(config_error(dit_text(R"({"sampler": "ddpm", "steps": 10, "execute": 5})")),
             Contains("inference.execute = 5") && Contains("model.action_horizon = 4"));
  CHECK_THAT(config_error(dit_text(R"({"sampler": "ddpm", "steps": 10, "execute": 4, "evals_per_tick": 1})")),
             Contains("inference.evals_per_tick is a streaming key"));
  CHECK_THAT(config_error(dit_text(R"({"sampler": "ddim", "steps": 5, "execute": 4, "primer": "zero"})")),
             Contains("inference.primer is a streaming key"));
  CHECK_THAT(config_error(dit_text(R"({"sampler": "ddpm", "steps": 10})")), Contains("missing key \"inference.execute\""));
  CHECK_THAT(config_error(dit_text(R"({"sampler": "foo", "steps": 10, "execute": 1})")),
             Contains("inference.sampler must be"));
  CHECK_THAT(config_error(dit_text(R"({"sampler": "streaming", "evals_per_tick": 1, "primer": "zero", "steps": 2})")),
             Contains("unknown key \"inference.steps\""));
  // The streaming rule N % T_a == 0 still holds for streaming.
  CHECK_THAT(config_error(dit_text(R"({"sampler": "streaming", "evals_per_tick": 1, "primer": "zero"})")),
             Contains("not a multiple of model.action_horizon"));
  // The direct constructor checks too.
  hdc::ScheduleConfig sc;
  sc.num_levels = 8;
  hdc::ChunkSamplerConfig cfg;
  cfg.sampler = hdc::Sampler::Ddim;
  cfg.steps = 3;
  CHECK_THROWS_WITH(hdc::ChunkSampler(hdc::NoiseSchedule(sc), cfg), Contains("inference.steps = 3"));
  cfg.steps = 4;
  cfg.execute = 5;
  CHECK_THROWS_WITH(hdc::ChunkSampler(hdc::NoiseSchedule(sc), cfg), Contains("inference.execute = 5"));
}

TEST_CASE("ddpm/ddim: BF16 and INT8 files work", "[ddpm][ddim]") {
  for (const char* name : {"tiny_ddpm_x0", "tiny_ddim"}) {
    INFO(name);
    const hdc::SafetensorsFile f = hdc::read_safetensors(kParity + "/" + name + ".safetensors");
    const hdc::HdcConfig c = hdc::parse_hdc_config(f.metadata.at("hdc.config"));
    const auto bf16 = model_from_bytes(model_bytes(c, f.tensors, hdc::DType::BF16));
    const auto i8 = model_from_bytes(hdc::serialize_safetensors(hdc::quantize_int8(c.model, f.tensors),
                                                                {{"hdc.config", hdc::to_json(c)}}));
    CHECK(bf16->dit().bf16_matrices() == bf16->dit().num_matrices());
    CHECK(i8->dit().int8_matrices() == i8->dit().num_matrices());
    for (const auto& m : {bf16, i8}) {
      CHECK(m->sampler() == c.inference.sampler);
      hdc::Controller ctl(m);
      const Run r = run(ctl, 6);
      for (const auto& a : r.actions)
        for (float v : a) CHECK(std::isfinite(v));
    }
  }
}
