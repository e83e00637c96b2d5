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
// paper_x0_int8: INT8 weight-only, against PyTorch on its dequantized weights.
TEST_CASE("DiT forward matches PyTorch: paper-size x0 and epsilon models", "[.paper]") {
  for (const char* name : {"paper_x0", "paper_eps", "paper_x0_int8"})
    for (hdc::Kernel k : {hdc::Kernel::Generic, hdc::Kernel::Auto}) {
      const double err = forward_parity(kPaperDir, name, k);
      INFO(name << " kernel " << hdc::kernel_name(k) << " max abs err " << err);
      CHECK(err <= 1e-5);
    }
}

TEST_CASE("streaming matches PyTorch for 50 ticks: paper-size models", "[.paper]") {
  for (const char* name : {"paper_x0", "paper_eps", "paper_x0_int8"}) {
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
  // {d_model, n_heads, obs_horizon}: head widths below, across and at 16 lanes (20, 8, 16);
  // 2, 5 (4 + 1) and 4 heads; more than 16 keys (the attention fallback).
  const int shapes[][3] = {{16, 2, 7}, {60, 3, 7}, {40, 5, 19}, {64, 4, 3}};
  for (const auto& sh : shapes) {
    hdc::HdcConfig cfg = small_config();
    cfg.model.obs_dim = 37;  // not a multiple of 8 or 16
    cfg.model.ffn_dim = 33;
    cfg.model.d_model = sh[0];
    cfg.model.n_heads = sh[1];
    cfg.model.obs_horizon = sh[2];  // 7: more tokens than one 4-token block
    const int to = sh[2];
    const auto tensors = random_tensors(cfg.model, 7);
    const hdc::DiT g(cfg.model, 8, tensors, hdc::Kernel::Generic);
    hdc::DiTWorkspace wg(g);
    std::vector<float> obs(static_cast<size_t>(to) * 37), noisy(12), a(12), b(12);
    hdc::Rng r(2);
    for (auto& x : obs) x = float(r.normal());
    for (auto& x : noisy) x = float(r.normal());
    const int lv[4] = {1, 2, 7, 8};
    g.forward(obs.data(), noisy.data(), lv, a.data(), wg);
    for (hdc::Kernel k : {hdc::Kernel::Avx2, hdc::Kernel::Avx512, hdc::Kernel::Neon}) {
      if (!hdc::kernel_supported(k)) continue;  // nothing to compare on this CPU
      INFO("kernel " << hdc::kernel_name(k) << " d_model " << sh[0] << " heads " << sh[1] << " T_o " << to);
      const hdc::DiT v(cfg.model, 8, tensors, k);
      hdc::DiTWorkspace wv(v);
      v.forward(obs.data(), noisy.data(), lv, b.data(), wv);
      for (int i = 0; i < 12; ++i) CHECK(std::abs(a[i] - b[i]) <= 1e-5);
    }
  }
  CHECK(hdc::resolve_kernel(hdc::Kernel::Generic) == hdc::Kernel::Generic);
  CHECK(hdc::kernel_supported(hdc::resolve_kernel(hdc::Kernel::Auto)));
#ifdef __aarch64__
  CHECK(hdc::resolve_kernel(hdc::Kernel::Auto) == hdc::Kernel::Neon);  // NEON is baseline there
  CHECK_FALSE(hdc::kernel_supported(hdc::Kernel::Avx2));
#else
  CHECK_FALSE(hdc::kernel_supported(hdc::Kernel::Neon));
#endif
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
  for (hdc::Kernel k : {hdc::Kernel::Generic, hdc::Kernel::Avx2, hdc::Kernel::Avx512, hdc::Kernel::Neon}) {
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

namespace {
// The float32 tensors of an INT8 model: every I8 matrix times its row scales, marked F32.
std::map<std::string, hdc::Tensor> dequantized(const std::map<std::string, hdc::Tensor>& q) {
  std::map<std::string, hdc::Tensor> f;
  for (const auto& [name, t] : q) {
    if (name.size() > 6 && name.compare(name.size() - 6, 6, ".scale") == 0) continue;
    hdc::Tensor x = t;
    if (t.stored == hdc::DType::I8) {
      const hdc::Tensor& s = q.at(name + ".scale");
      const size_t cols = t.data.size() / s.data.size();
      for (size_t i = 0; i < x.data.size(); ++i) x.data[i] *= s.data[i / cols];
      x.stored = hdc::DType::F32;
    }
    f[name] = std::move(x);
  }
  return f;
}
}  // namespace

TEST_CASE("DiT keeps I8-stored matrices in INT8 with the result of its dequantized float32 weights", "[dit][int8]") {
  hdc::HdcConfig cfg = small_config();
  cfg.model.obs_dim = 37;  // partial 16-output groups and an odd input count
  cfg.model.d_model = 48;  // in_proj has 144 rows: three panels, the last one partial
  cfg.model.n_heads = 4;
  cfg.model.ffn_dim = 80;
  cfg.model.obs_horizon = 7;  // more tokens than one 4-token block
  const auto q = hdc::quantize_int8(cfg.model, random_tensors(cfg.model, 11));
  const auto f32 = dequantized(q);
  std::vector<float> obs(7 * 37), noisy(12);
  hdc::Rng r(4);
  for (auto& x : obs) x = float(r.normal());
  for (auto& x : noisy) x = float(r.normal());
  const int lv[4] = {1, 3, 6, 8};
  for (hdc::Kernel k : {hdc::Kernel::Generic, hdc::Kernel::Avx2, hdc::Kernel::Avx512, hdc::Kernel::Neon}) {
    if (!hdc::kernel_supported(k)) continue;
    INFO("kernel " << hdc::kernel_name(k));
    const hdc::DiT h(cfg.model, 8, q, k), f(cfg.model, 8, f32, k);
    CHECK(h.num_matrices() > 0);
    CHECK(h.int8_matrices() == h.num_matrices());
    CHECK(h.bf16_matrices() == 0);
    CHECK(f.int8_matrices() == 0);
    CHECK(h.num_params() == f.num_params());
    // A quarter of the matrix bytes per tick, plus a scale beside each bias.
    const double ratio = double(h.encode_bytes() + h.decode_bytes()) / double(f.encode_bytes() + f.decode_bytes());
    CHECK(ratio > 0.25);
    CHECK(ratio < 0.35);
    CHECK(h.weight_bytes() < f.weight_bytes());
    hdc::DiTWorkspace wh(h), wf(f);
    std::vector<float> a(12), b(12);
    h.forward(obs.data(), noisy.data(), lv, a.data(), wh);
    f.forward(obs.data(), noisy.data(), lv, b.data(), wf);
    double scale = 1.0, err = 0.0;
    for (int i = 0; i < 12; ++i) {
      CHECK(std::isfinite(a[i]));
      scale = std::max(scale, double(std::abs(b[i])));
      err = std::max(err, double(std::abs(a[i] - b[i])));
    }
    INFO("max abs err " << err << ", output scale " << scale);
    CHECK(err <= 1e-5 * scale);
  }
  // The constructor's own checks (Model checks files first, with the file's name).
  auto bad = q;
  bad.erase("encoder.layers.0.linear1.weight.scale");
  CHECK_THROWS_WITH(hdc::DiT(cfg.model, 8, bad), Catch::Contains("encoder.layers.0.linear1.weight.scale"));
  bad = q;
  bad["head.weight.scale"].shape = {3, 1};
  CHECK_THROWS_WITH(hdc::DiT(cfg.model, 8, bad), Catch::Contains("head.weight.scale") && Catch::Contains("[3, 1]"));
  bad = q;
  bad["head.bias"].stored = hdc::DType::I8;
  CHECK_THROWS_WITH(hdc::DiT(cfg.model, 8, bad), Catch::Contains("\"head.bias\" is I8"));
  bad = q;
  bad["head.weight"].data[0] = 200.0f;
  CHECK_THROWS_WITH(hdc::DiT(cfg.model, 8, bad), Catch::Contains("\"head.weight\" is I8 but holds 200"));
  // Through a file and the model loader too: the same result as the DiT built directly.
  const auto m = model_from_bytes(model_bytes(cfg, q));
  CHECK(m->dit().int8_matrices() == m->dit().num_matrices());
  const hdc::DiT direct(cfg.model, 8, q);
  hdc::DiTWorkspace w1(m->dit()), w2(direct);
  std::vector<float> a(12), b(12);
  m->dit().forward(obs.data(), noisy.data(), lv, a.data(), w1);
  direct.forward(obs.data(), noisy.data(), lv, b.data(), w2);
  for (int i = 0; i < 12; ++i) CHECK(a[i] == b[i]);
}

TEST_CASE("quantize_int8: symmetric per-row scales, integers in [-127, 127], within half a step", "[dit][int8]") {
  const auto cfg = small_config();
  auto t = random_tensors(cfg.model, 12);
  for (auto& v : t["head.weight"].data) v = 0.0f;  // an all-zero matrix gets scale 1, not 0
  const auto q = hdc::quantize_int8(cfg.model, t);
  int matrices = 0;
  for (const auto& spec : hdc::expected_tensors(cfg.model)) {
    const hdc::Tensor& w = q.at(spec.name);
    if (!hdc::is_linear_weight(spec)) {
      CHECK(w.stored == hdc::DType::F32);
      CHECK(q.count(spec.name + ".scale") == 0);
      CHECK(w.data == t.at(spec.name).data);
      continue;
    }
    ++matrices;
    INFO(spec.name);
    CHECK(w.stored == hdc::DType::I8);
    const hdc::Tensor& s = q.at(spec.name + ".scale");
    REQUIRE(s.shape == std::vector<int64_t>{spec.shape[0]});
    const size_t cols = size_t(spec.shape[1]);
    for (size_t r = 0; r < s.data.size(); ++r) {
      CHECK(s.data[r] > 0.0f);
      float peak = 0.0f;
      for (size_t i = 0; i < cols; ++i) {
        const float v = w.data[r * cols + i], orig = t.at(spec.name).data[r * cols + i];
        CHECK(v == std::nearbyint(v));
        CHECK(std::abs(v) <= 127.0f);
        CHECK(std::abs(v * s.data[r] - orig) <= 0.5f * s.data[r] * (1 + 1e-6f));
        peak = std::max(peak, std::abs(v));
      }
      CHECK(peak == (spec.name == "head.weight" ? 0.0f : 127.0f));
    }
  }
  CHECK(matrices == 2 + 4 * 1 + 6 * 2 + 3);  // embeddings, encoder, decoder, time MLP and head
}
