// The model check: hdc.config and tensors against each other, each failure named.
#include "test_model_util.h"

using namespace hdc_test;

namespace {

// Expects loading to fail with `status` and a message containing every fragment.
void rejects_model(const std::vector<uint8_t>& bytes, hdc::Status status, std::initializer_list<const char*> fragments) {
  try {
    model_from_bytes(bytes);
    FAIL("accepted a bad model");
  } catch (const hdc::Error& e) {
    const std::string msg = e.what();
    INFO(msg);
    CHECK(e.status() == status);
    for (const char* f : fragments) CHECK(msg.find(f) != std::string::npos);
  }
}

std::vector<uint8_t> with_config_text(const std::string& text) {
  const auto cfg = small_config();
  return hdc::serialize_safetensors(random_tensors(cfg.model, 1), {{"hdc.config", text}});
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  REQUIRE(p != std::string::npos);
  return s.replace(p, from.size(), to);
}

}  // namespace

TEST_CASE("model: a valid file loads with its config", "[model]") {
  const auto cfg = small_config(hdc::Prediction::Epsilon);
  const auto m = model_from_bytes(model_bytes(cfg, random_tensors(cfg.model, 1)));
  CHECK(m->model_config().prediction == hdc::Prediction::Epsilon);
  CHECK(m->schedule().num_levels() == 8);
  CHECK(m->num_params() > 0);
  CHECK(m->memory_bytes() >= m->dit().weight_bytes());
  CHECK(m->metadata().count("hdc.config") == 1);
  const auto fixture = hdc::Model::load(HDC_TEST_DATA_DIR "/parity/tiny_eps.safetensors");
  CHECK(fixture->config().inference.evals_per_tick == 2);
  CHECK(fixture->config().schedule.clip_sample == 3.0);
}

TEST_CASE("model: inference.sampling is optional and round-trips", "[model]") {
  const std::string good = hdc::to_json(small_config());
  INFO(good);
  REQUIRE(good.find("\"sampling\":\"stochastic\"") != std::string::npos);
  const auto tensors = random_tensors(small_config().model, 1);
  const auto load = [&](const std::string& text) {
    return model_from_bytes(hdc::serialize_safetensors(tensors, {{"hdc.config", text}}));
  };
  // Files written before the key existed mean the design's stochastic streaming.
  CHECK(load(replace(good, ",\"sampling\":\"stochastic\"", ""))->config().inference.sampling == hdc::Sampling::Stochastic);
  const auto det = load(replace(good, "\"stochastic\"", "\"deterministic\""));
  CHECK(det->config().inference.sampling == hdc::Sampling::Deterministic);
  CHECK(hdc::parse_hdc_config(hdc::to_json(det->config())).inference.sampling == hdc::Sampling::Deterministic);
}

TEST_CASE("model: hdc.config errors name the field", "[model]") {
  const std::string good = hdc::to_json(small_config());
  rejects_model(hdc::serialize_safetensors(random_tensors(small_config().model, 1), {}), hdc::Status::Format,
                {"no \"hdc.config\""});
  rejects_model(with_config_text("{not json"), hdc::Status::Format, {"hdc.config", "not valid JSON"});
  rejects_model(with_config_text("[]"), hdc::Status::Format, {"must be a JSON object"});
  rejects_model(with_config_text(R"({"model":{}, "schedule":{}})"), hdc::Status::Format, {"missing key \"model."});
  rejects_model(with_config_text(replace(good, "\"inference\":", "\"inferenc\":")), hdc::Status::Format,
                {"missing required section \"inference\""});
  rejects_model(with_config_text(replace(good, "\"ffn_dim\":24", "\"ffn_dim\":24,\"dropout\":0")), hdc::Status::Format,
                {"unknown key \"model.dropout\""});
  rejects_model(with_config_text(replace(good, "\"ffn_dim\":24,", "")), hdc::Status::Format, {"missing key \"model.ffn_dim\""});
  rejects_model(with_config_text(replace(good, "\"ffn_dim\":24", "\"ffn_dim\":24.5")), hdc::Status::Format,
                {"model.ffn_dim must be an integer"});
  rejects_model(with_config_text(replace(good, "\"ffn_dim\":24", "\"ffn_dim\":18446744073709551615")),
                hdc::Status::Format, {"model.ffn_dim = 18446744073709551615 is outside [-2147483648, 2147483647]"});
  rejects_model(with_config_text(replace(good, "\"ffn_dim\":24", "\"ffn_dim\":0")), hdc::Status::Format,
                {"model.ffn_dim = 0 is outside"});
  rejects_model(with_config_text(replace(good, "\"n_heads\":2", "\"n_heads\":3")), hdc::Status::Format,
                {"not divisible by model.n_heads"});
  rejects_model(with_config_text(replace(good, "\"x0\"", "\"v\"")), hdc::Status::Format, {"model.prediction"});
  rejects_model(with_config_text(replace(good, "\"num_levels\":8", "\"num_levels\":6")), hdc::Status::Format,
                {"schedule.num_levels = 6 is not a multiple of model.action_horizon = 4"});
  rejects_model(with_config_text(replace(good, "\"evals_per_tick\":1", "\"evals_per_tick\":3")), hdc::Status::Format,
                {"inference.evals_per_tick = 3"});
  rejects_model(with_config_text(replace(good, "\"zero\"", "\"gauss\"")), hdc::Status::Format, {"inference.primer"});
  rejects_model(with_config_text(replace(good, "\"stochastic\"", "\"greedy\"")), hdc::Status::Format,
                {"inference.sampling must be \"stochastic\" or \"deterministic\", got \"greedy\""});
  rejects_model(with_config_text(replace(good, "\"sampling\":\"stochastic\"", "\"sampling\":0")), hdc::Status::Format,
                {"inference.sampling"});
  rejects_model(with_config_text(replace(good, "\"sampling\":", "\"samplin\":")), hdc::Status::Format,
                {"unknown key \"inference.samplin\""});
  rejects_model(with_config_text(replace(good, "\"squaredcos_cap_v2\"", "\"cosine\"")), hdc::Status::Format,
                {"schedule.beta_schedule"});
  rejects_model(with_config_text(replace(good, "\"clip_sample\":0.0", "\"clip_sample\":-1")), hdc::Status::Format,
                {"clip_sample"});
  rejects_model(with_config_text(replace(good, "{\"inference\"", "{\"robot\":7,\"inference\"")), hdc::Status::Format,
                {"robot must be a string"});
  rejects_model(with_config_text(replace(good, "{\"inference\"", "{\"control_hz\":-5,\"inference\"")),
                hdc::Status::Format, {"control_hz"});
}

TEST_CASE("model: tensors must match hdc.config exactly and be finite", "[model]") {
  const auto cfg = small_config();
  auto t = random_tensors(cfg.model, 2);
  t.erase("decoder.layers.1.multihead_attn.out_proj.bias");
  rejects_model(model_bytes(cfg, t), hdc::Status::Format, {"missing tensor \"decoder.layers.1.multihead_attn.out_proj.bias\""});

  t = random_tensors(cfg.model, 2);
  t["decoder.layers.2.norm1.weight"] = t["ln_f.weight"];  // a third decoder layer the config does not have
  rejects_model(model_bytes(cfg, t), hdc::Status::Format, {"unexpected tensor \"decoder.layers.2.norm1.weight\""});

  hdc::HdcConfig wrong = cfg;  // file holds obs_dim 6, config claims 7
  wrong.model.obs_dim = 7;
  t = random_tensors(cfg.model, 2);
  rejects_model(model_bytes(wrong, t), hdc::Status::Shape,
                {"tensor \"obs_emb.weight\" has shape [16, 6]", "obs_dim 7", "needs [16, 7] = [d_model, obs_dim]"});

  t = random_tensors(cfg.model, 2);
  t["encoder.layers.0.linear1.weight"].data[5] = std::nanf("");
  rejects_model(model_bytes(cfg, t), hdc::Status::NonFinite,
                {"tensor \"encoder.layers.0.linear1.weight\" has a non-finite value at flat index 5"});
  t = random_tensors(cfg.model, 2);
  t["head.bias"].data[1] = INFINITY;
  rejects_model(model_bytes(cfg, t), hdc::Status::NonFinite, {"tensor \"head.bias\""});

  t = random_tensors(cfg.model, 2);
  t["norm.act_std"].data[2] = 0.0f;
  rejects_model(model_bytes(cfg, t), hdc::Status::Format, {"tensor \"norm.act_std\"[2]", "must be > 0"});
}

TEST_CASE("model: F16 and BF16 files load as float32", "[model]") {
  const auto cfg = small_config();
  const auto t = random_tensors(cfg.model, 3);
  const auto f32 = model_from_bytes(model_bytes(cfg, t));
  for (hdc::DType dt : {hdc::DType::F16, hdc::DType::BF16}) {
    const auto h = model_from_bytes(model_bytes(cfg, t, dt));
    hdc::DiTWorkspace w1(f32->dit()), w2(h->dit());
    std::vector<float> obs(12, 0.5f), noisy(12, -0.25f), a(12), b(12);
    const int lv[4] = {2, 4, 6, 8};
    f32->dit().forward(obs.data(), noisy.data(), lv, a.data(), w1);
    h->dit().forward(obs.data(), noisy.data(), lv, b.data(), w2);
    const double tol = dt == hdc::DType::F16 ? 0.02 : 0.1;  // weight rounding, not a loader error
    bool differs = false;
    for (int i = 0; i < 12; ++i) {
      CHECK(std::abs(a[i] - b[i]) <= tol);
      differs |= a[i] != b[i];
    }
    CHECK(differs);  // the rounding really happened
  }
}

TEST_CASE("model: hdc.config duplicate keys and deep nesting are refused (the JSON intake)", "[model][json]") {
  const std::string good = hdc::to_json(small_config());
  // A second "sampling" used to win silently and flip a deterministic model to stochastic.
  const std::string twice = replace(good, "\"sampling\":\"stochastic\"",
                                    "\"sampling\":\"deterministic\",\"sampling\":\"stochastic\"");
  const std::string at = std::to_string(twice.rfind("\"sampling\""));
  const std::string want = "hdc.config: duplicate key \"sampling\" in \"inference\" at byte " + at;
  rejects_model(with_config_text(twice), hdc::Status::Format, {want.c_str()});
  CHECK_THROWS_WITH(hdc::parse_hdc_config(twice), want);
  rejects_model(with_config_text(replace(good, "\"model\":{", "\"model\":{\"d_model\":8,")), hdc::Status::Format,
                {"duplicate key \"d_model\" in \"model\""});
  rejects_model(with_config_text(replace(good, "\"inference\":{", "\"robot\":\"h1\",\"robot\":\"h1\",\"inference\":{")),
                hdc::Status::Format, {"duplicate key \"robot\" in the top-level object"});
  // 200 KB of nesting in the config (a stack overflow before) and in its observation section.
  rejects_model(with_config_text("{\"model\": " + std::string(200000, '[') + "}"), hdc::Status::Format,
                {"hdc.config: nesting deeper than 64 levels (the limit) at byte 73 in \"model[0]"});
  std::string deep_obs = "{\"observation\": ";
  for (int i = 0; i < 40000; ++i) deep_obs += "{\"a\":";
  rejects_model(with_config_text(deep_obs), hdc::Status::Format, {"nesting deeper than 64 levels", "\"observation.a.a"});
}

TEST_CASE("model: INT8 files are checked tensor by tensor", "[model][int8]") {
  const auto cfg = small_config();
  const auto q = hdc::quantize_int8(cfg.model, random_tensors(cfg.model, 4));
  CHECK(model_from_bytes(model_bytes(cfg, q))->dit().int8_matrices() == 21);
  auto t = q;
  t.erase("head.weight.scale");
  rejects_model(model_bytes(cfg, t), hdc::Status::Format, {"missing tensor \"head.weight.scale\"", "[3]"});
  t = q;
  t["head.weight.scale"].shape = {1, 3};
  rejects_model(model_bytes(cfg, t), hdc::Status::Shape, {"tensor \"head.weight.scale\" has shape [1, 3]"});
  t = q;
  t["time_mlp.0.weight.scale"].data[5] = 0.0f;
  rejects_model(model_bytes(cfg, t), hdc::Status::Format, {"tensor \"time_mlp.0.weight.scale\"[5]", "finite and > 0"});
  t = q;
  t["time_mlp.0.weight.scale"].data[2] = NAN;
  rejects_model(model_bytes(cfg, t), hdc::Status::Format, {"tensor \"time_mlp.0.weight.scale\"[2]"});
  // BF16 scales (every float tensor of the file BF16), an I8 vector, an I8 position table, a
  // scale for a float matrix.
  rejects_model(model_bytes(cfg, q, hdc::DType::BF16), hdc::Status::Format,
                {"tensor \"obs_emb.weight.scale\" is BF16, must be F32"});
  t = q;
  for (auto& v : t["head.bias"].data) v = 1.0f;
  t["head.bias"].stored = hdc::DType::I8;
  rejects_model(model_bytes(cfg, t), hdc::Status::Format, {"tensor \"head.bias\" is I8", "linear weight matrices"});
  t = q;
  for (auto& v : t["obs_pos_emb"].data) v = 0.0f;
  t["obs_pos_emb"].stored = hdc::DType::I8;
  rejects_model(model_bytes(cfg, t), hdc::Status::Format, {"tensor \"obs_pos_emb\" is I8"});
  t = random_tensors(cfg.model, 4);
  t["head.weight.scale"] = q.at("head.weight.scale");
  rejects_model(model_bytes(cfg, t), hdc::Status::Format, {"unexpected tensor \"head.weight.scale\""});
}
