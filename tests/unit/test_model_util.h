// Helpers shared by the model/DiT/controller tests: random models built in C++, model files
// as bytes, and the parity checks against fixtures written by hdc_training.fixtures.
#pragma once

#include <catch2/catch.hpp>

#include <cmath>
#include <map>
#include <memory>
#include <string>

#include "hdc/controller.h"
#include "hdc/model.h"
#include "hdc/rng.h"
#include "hdc/safetensors.h"

namespace hdc_test {

inline hdc::HdcConfig small_config(hdc::Prediction pred = hdc::Prediction::X0) {
  hdc::HdcConfig c;
  c.model.obs_dim = 6;
  c.model.action_dim = 3;
  c.model.obs_horizon = 2;
  c.model.action_horizon = 4;
  c.model.d_model = 16;
  c.model.n_heads = 2;
  c.model.n_enc_layers = 1;
  c.model.n_dec_layers = 2;
  c.model.ffn_dim = 24;
  c.model.prediction = pred;
  c.schedule.num_levels = 8;
  c.inference.evals_per_tick = 1;
  c.json = hdc::to_json(c);
  return c;
}

// Every expected tensor with N(0, scale²) values; std tensors positive.
inline std::map<std::string, hdc::Tensor> random_tensors(const hdc::ModelConfig& m, uint64_t seed, double scale = 0.3) {
  hdc::Rng rng(seed);
  std::map<std::string, hdc::Tensor> t;
  for (const auto& s : hdc::expected_tensors(m)) {
    hdc::Tensor x;
    x.shape = s.shape;
    int64_t n = 1;
    for (int64_t d : s.shape) n *= d;
    x.data.resize(static_cast<size_t>(n));
    const bool is_std = s.name.find("_std") != std::string::npos;
    for (auto& v : x.data) v = static_cast<float>(is_std ? 0.5 + rng.uniform() : scale * rng.normal());
    t[s.name] = std::move(x);
  }
  return t;
}

inline std::vector<uint8_t> model_bytes(const hdc::HdcConfig& c, const std::map<std::string, hdc::Tensor>& t,
                                        hdc::DType dtype = hdc::DType::F32) {
  return hdc::serialize_safetensors(t, {{"hdc.config", hdc::to_json(c)}}, dtype);
}

inline std::shared_ptr<const hdc::Model> model_from_bytes(const std::vector<uint8_t>& b,
                                                          hdc::Kernel k = hdc::Kernel::Auto) {
  return hdc::Model::from_file(hdc::parse_safetensors(b.data(), b.size(), "<test>"), "<test>", k);
}

inline const hdc::Tensor& tensor(const hdc::SafetensorsFile& f, const std::string& name) {
  auto it = f.tensors.find(name);
  if (it == f.tensors.end()) FAIL("fixture has no tensor " << name);
  return it->second;
}

// The C++ forward on every case of NAME.cases.safetensors; returns the max abs error.
inline double forward_parity(const std::string& dir, const std::string& name, hdc::Kernel kernel) {
  const auto model = hdc::Model::load(dir + "/" + name + ".safetensors", kernel);
  const auto cases = hdc::read_safetensors(dir + "/" + name + ".cases.safetensors");
  const auto& obs = tensor(cases, "obs");
  const auto& noisy = tensor(cases, "noisy");
  const auto& lv = tensor(cases, "levels");
  const auto& out = tensor(cases, "out");
  const auto& m = model->model_config();
  const int64_t B = obs.shape.at(0), no = int64_t(m.obs_horizon) * m.obs_dim, na = int64_t(m.action_horizon) * m.action_dim;
  REQUIRE(obs.numel() == B * no);
  REQUIRE(out.numel() == B * na);
  hdc::DiTWorkspace ws(model->dit());
  std::vector<float> y(static_cast<size_t>(na));
  std::vector<int> levels(static_cast<size_t>(m.action_horizon));
  double err = 0.0;
  for (int64_t b = 0; b < B; ++b) {
    for (int i = 0; i < m.action_horizon; ++i) levels[i] = static_cast<int>(lv.data[b * m.action_horizon + i]);
    model->dit().forward(&obs.data[b * no], &noisy.data[b * na], levels.data(), y.data(), ws);
    for (int64_t i = 0; i < na; ++i) err = std::max(err, double(std::abs(y[i] - out.data[b * na + i])));
  }
  return err;
}

// 50 deterministic ticks (σ = 0) of hdc::Controller against StreamingPolicy; max abs error.
inline double stream_parity(const std::string& dir, const std::string& name, int* ticks_out = nullptr) {
  const auto model = hdc::Model::load(dir + "/" + name + ".safetensors");
  const auto cases = hdc::read_safetensors(dir + "/" + name + ".cases.safetensors");
  const auto& obs = tensor(cases, "stream_obs");
  const auto& act = tensor(cases, "stream_actions");
  hdc::ControllerParams p;
  p.sampling = hdc::Sampling::Deterministic;
  hdc::Controller c(model, p);
  const int od = c.obs_dim(), ad = c.action_dim();
  const int ticks = static_cast<int>(act.shape.at(0));
  REQUIRE(c.reset(&obs.data[0]) == hdc::Status::Ok);
  std::vector<float> a(static_cast<size_t>(ad));
  double err = 0.0;
  for (int t = 0; t < ticks; ++t) {
    REQUIRE(c.step(&obs.data[static_cast<size_t>(t + 1) * od], a.data()) == hdc::Status::Ok);
    for (int j = 0; j < ad; ++j) err = std::max(err, double(std::abs(a[j] - act.data[size_t(t) * ad + j])));
  }
  if (ticks_out) *ticks_out = ticks;
  return err;
}

}  // namespace hdc_test
