// DiT forward against the PyTorch reference (fixtures from hdc_training.fixtures) and its
// structural properties.
#include "test_model_util.h"

using namespace hdc_test;

namespace {
const std::string kTinyDir = HDC_TEST_DATA_DIR "/parity";
const std::string kPaperDir = HDC_BINARY_DIR "/parity";
}  // namespace

TEST_CASE("DiT forward matches PyTorch: tiny x0 and epsilon models", "[dit][parity]") {
  for (const char* name : {"tiny_x0", "tiny_eps"})
    for (hdc::Kernel k : {hdc::Kernel::Generic, hdc::Kernel::Auto}) {
      INFO(name << " kernel " << hdc::kernel_name(k));
      CHECK(forward_parity(kTinyDir, name, k) <= 1e-5);
    }
}

TEST_CASE("streaming matches PyTorch for 50 ticks: tiny x0 (E=1) and epsilon (E=2, clip)", "[controller][parity]") {
  for (const char* name : {"tiny_x0", "tiny_eps"}) {
    int ticks = 0;
    const double err = stream_parity(kTinyDir, name, &ticks);
    INFO(name);
    CHECK(ticks == 50);
    CHECK(err <= 1e-4);
  }
}

// Paper-size fixtures are generated at test time (tests/parity.cmake); hidden from discovery.
TEST_CASE("DiT forward matches PyTorch: paper-size x0 and epsilon models", "[.paper]") {
  for (const char* name : {"paper_x0", "paper_eps"})
    for (hdc::Kernel k : {hdc::Kernel::Generic, hdc::Kernel::Auto}) {
      const double err = forward_parity(kPaperDir, name, k);
      INFO(name << " kernel " << hdc::kernel_name(k) << " max abs err " << err);
      CHECK(err <= 1e-5);
    }
}

TEST_CASE("streaming matches PyTorch for 50 ticks: paper-size models", "[.paper]") {
  for (const char* name : {"paper_x0", "paper_eps"}) {
    const double err = stream_parity(kPaperDir, name);
    INFO(name << " max abs err " << err);
    CHECK(err <= 1e-4);
  }
}

TEST_CASE("DiT decoder is causal and uses the level of each action", "[dit]") {
  const auto cfg = small_config();
  const auto model = model_from_bytes(model_bytes(cfg, random_tensors(cfg.model, 5)));
  const auto& dit = model->dit();
  hdc::DiTWorkspace ws(dit);
  const int ta = cfg.model.action_horizon, ad = cfg.model.action_dim;
  std::vector<float> obs(size_t(cfg.model.obs_horizon) * cfg.model.obs_dim, 0.3f), noisy(size_t(ta) * ad, 0.1f);
  std::vector<int> lv = {2, 4, 6, 8};
  std::vector<float> a(noisy.size()), b(noisy.size());
  dit.forward(obs.data(), noisy.data(), lv.data(), a.data(), ws);
  noisy[2 * ad] += 1.0f;  // change action 2 and the level of action 3
  lv[3] = 1;
  dit.forward(obs.data(), noisy.data(), lv.data(), b.data(), ws);
  for (int i = 0; i < 2 * ad; ++i) CHECK(a[i] == b[i]);
  bool later_changed = false;
  for (size_t i = 2 * ad; i < a.size(); ++i) later_changed |= a[i] != b[i];
  CHECK(later_changed);
}

TEST_CASE("DiT: tabulated and per-call level embeddings agree, encode is reused by decode", "[dit]") {
  const auto cfg = small_config();
  const auto tensors = random_tensors(cfg.model, 6);
  const hdc::DiT tab(cfg.model, cfg.schedule.num_levels, tensors);
  const hdc::DiT direct(cfg.model, cfg.schedule.num_levels, tensors, hdc::Kernel::Auto, 0);
  hdc::DiTWorkspace w1(tab), w2(direct);
  std::vector<float> obs(size_t(cfg.model.obs_horizon) * cfg.model.obs_dim), noisy(12), a(12), b(12), c(12);
  hdc::Rng r(1);
  for (auto& v : obs) v = float(r.normal());
  for (auto& v : noisy) v = float(r.normal());
  const int lv[4] = {0, 3, 5, 8};
  tab.forward(obs.data(), noisy.data(), lv, a.data(), w1);
  direct.forward(obs.data(), noisy.data(), lv, b.data(), w2);
  for (int i = 0; i < 12; ++i) CHECK(a[i] == b[i]);
  tab.decode(noisy.data(), lv, c.data(), w1);  // memory of the last encode
  for (int i = 0; i < 12; ++i) CHECK(a[i] == c[i]);
}

TEST_CASE("DiT kernels agree with each other", "[dit]") {
  hdc::HdcConfig cfg = small_config();
  cfg.model.obs_dim = 37;  // not a multiple of 8 or 16
  cfg.model.ffn_dim = 33;
  cfg.model.obs_horizon = 7;  // more tokens than one 4-token block
  const auto tensors = random_tensors(cfg.model, 7);
  const hdc::DiT g(cfg.model, 8, tensors, hdc::Kernel::Generic);
  hdc::DiTWorkspace wg(g);
  std::vector<float> obs(7 * 37), noisy(12), a(12), b(12);
  hdc::Rng r(2);
  for (auto& x : obs) x = float(r.normal());
  for (auto& x : noisy) x = float(r.normal());
  const int lv[4] = {1, 2, 7, 8};
  g.forward(obs.data(), noisy.data(), lv, a.data(), wg);
  for (hdc::Kernel k : {hdc::Kernel::Avx2, hdc::Kernel::Avx512}) {
    if (!hdc::kernel_supported(k)) continue;  // nothing to compare on this CPU
    INFO("kernel " << hdc::kernel_name(k));
    const hdc::DiT v(cfg.model, 8, tensors, k);
    hdc::DiTWorkspace wv(v);
    v.forward(obs.data(), noisy.data(), lv, b.data(), wv);
    for (int i = 0; i < 12; ++i) CHECK(std::abs(a[i] - b[i]) <= 1e-5);
  }
  CHECK(hdc::resolve_kernel(hdc::Kernel::Generic) == hdc::Kernel::Generic);
  CHECK(hdc::kernel_supported(hdc::resolve_kernel(hdc::Kernel::Auto)));
}

TEST_CASE("DiT counts the bytes and multiply-adds of its linear layers", "[dit]") {
  hdc::HdcConfig cfg = small_config();
  cfg.model.obs_dim = 37;
  cfg.model.ffn_dim = 33;
  const hdc::ModelConfig& c = cfg.model;
  const hdc::DiT dit(c, 8, random_tensors(c, 10));
  const int64_t d = c.d_model, f = c.ffn_dim, ne = c.n_enc_layers, nd = c.n_dec_layers;
  const int64_t layer = 3 * d * d + d * d + f * d + d * f;
  CHECK(dit.encode_macs() == c.obs_horizon * (d * c.obs_dim + ne * layer + nd * 2 * d * d));
  CHECK(dit.decode_macs() == c.action_horizon * (d * c.action_dim + nd * (layer + 2 * d * d) + c.action_dim * d));
  // float32 panels pad the outputs to 16; biases are read unpadded.
  auto lin = [](int64_t out, int64_t in) { return size_t(((out + 15) / 16 * 16) * in * 4 + out * 4); };
  const int64_t a = c.action_dim;
  CHECK(dit.decode_bytes() ==
        lin(d, a) + nd * (lin(3 * d, d) + 3 * lin(d, d) + lin(f, d) + lin(d, f)) + lin(a, d));
}

TEST_CASE("DiT rejects a missing or misshapen tensor and an unsupported kernel", "[dit]") {
  const auto cfg = small_config();
  auto t = random_tensors(cfg.model, 8);
  t.erase("head.bias");
  CHECK_THROWS_WITH(hdc::DiT(cfg.model, 8, t), Catch::Contains("head.bias"));
  t = random_tensors(cfg.model, 8);
  t["ln_f.weight"].shape = {2, 8};
  CHECK_THROWS_WITH(hdc::DiT(cfg.model, 8, t), Catch::Contains("ln_f.weight") && Catch::Contains("[d_model]"));
  if (!hdc::kernel_supported(hdc::Kernel::Avx2))
    CHECK_THROWS_AS(hdc::DiT(cfg.model, 8, random_tensors(cfg.model, 8), hdc::Kernel::Avx2), hdc::Error);
}

TEST_CASE("DiT keeps BF16-stored matrices in BF16 with the float32 result of the same values", "[dit][bf16]") {
  hdc::HdcConfig cfg = small_config();
  cfg.model.obs_dim = 37;  // odd input counts: a bf16 pair with one input
  cfg.model.ffn_dim = 33;
  // The same weights twice: a BF16 file, and its (exact) float32 values marked as F32.
  const std::vector<uint8_t> bytes16 = model_bytes(cfg, random_tensors(cfg.model, 9), hdc::DType::BF16);
  const hdc::SafetensorsFile f16 = hdc::parse_safetensors(bytes16.data(), bytes16.size(), "<bf16>");
  std::map<std::string, hdc::Tensor> t32 = f16.tensors;
  for (auto& kv : t32) kv.second.stored = hdc::DType::F32;
  std::vector<float> obs(4 * 37), noisy(12);
  hdc::Rng r(3);
  for (auto& x : obs) x = float(r.normal());
  for (auto& x : noisy) x = float(r.normal());
  const int lv[4] = {2, 4, 6, 8};
  for (hdc::Kernel k : {hdc::Kernel::Generic, hdc::Kernel::Avx2, hdc::Kernel::Avx512}) {
    if (!hdc::kernel_supported(k)) continue;
    INFO("kernel " << hdc::kernel_name(k));
    const hdc::DiT h(cfg.model, 8, f16.tensors, k), f(cfg.model, 8, t32, k);
    CHECK(h.num_matrices() > 0);
    CHECK(h.bf16_matrices() == h.num_matrices());
    CHECK(f.bf16_matrices() == 0);
    CHECK(h.num_params() == f.num_params());
    // Half the matrix bytes per tick (biases stay float32).
    const double ratio = double(h.encode_bytes() + h.decode_bytes()) / double(f.encode_bytes() + f.decode_bytes());
    CHECK(ratio < 0.6);
    CHECK(ratio > 0.5);
    CHECK(h.weight_bytes() < f.weight_bytes());
    hdc::DiTWorkspace wh(h), wf(f);
    std::vector<float> a(12), b(12);
    h.forward(obs.data(), noisy.data(), lv, a.data(), wh);
    f.forward(obs.data(), noisy.data(), lv, b.data(), wf);
    for (int i = 0; i < 12; ++i) {
      CHECK(std::isfinite(a[i]));
      CHECK(a[i] == b[i]);  // same products in the same order
    }
  }
  // Through the model loader too.
  const auto m = model_from_bytes(bytes16);
  CHECK(m->dit().bf16_matrices() == m->dit().num_matrices());
}
