// hdc.config parsing and validation (docs/design.md, "Tensor names").
#include "hdc/model_config.h"

#include <nlohmann/json.hpp>

#include "json_dom.h"

#include <cmath>
#include <cstdint>
#include <set>

#include "hdc/checked.h"

namespace hdc {
namespace {

using nlohmann::json;

[[noreturn]] void bad(const std::string& msg) { throw Error(Status::Format, "hdc.config: " + msg); }

// Sizes beyond these are not a controller any more; they are a corrupt or hostile file.
constexpr int kMaxDim = 1 << 16, kMaxWidth = 1 << 14, kMaxHorizon = 1024, kMaxLayers = 256;

void check_range(const char* field, int v, int lo, int hi) {
  if (v < lo || v > hi)
    bad(std::string(field) + " = " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
        std::to_string(hi) + "]");
}

const json& section(const json& j, const char* name) {
  auto it = j.find(name);
  if (it == j.end()) bad(std::string("missing required section \"") + name + "\"");
  if (!it->is_object()) bad(std::string("\"") + name + "\" must be an object");
  return *it;
}

// Exactly these keys (and any of the `optional` ones): an unknown or missing key is an error.
void exact_keys(const json& obj, const char* sec, std::initializer_list<const char*> keys,
                std::initializer_list<const char*> optional = {}) {
  std::set<std::string> want(keys.begin(), keys.end());
  std::set<std::string> allowed(want);
  allowed.insert(optional.begin(), optional.end());
  for (auto it = obj.begin(); it != obj.end(); ++it)
    if (!allowed.count(it.key())) bad(std::string("unknown key \"") + sec + "." + it.key() + "\"");
  for (const auto& k : want)
    if (!obj.contains(k)) bad(std::string("missing key \"") + sec + "." + k + "\"");
}

int get_int(const json& obj, const char* sec, const char* key) {
  const json& v = obj.at(key);
  const std::string f = std::string(sec) + "." + key;
  if (!v.is_number_integer()) bad(f + " must be an integer, got " + v.dump());
  // Read unsigned and signed separately, narrowed by the one checked conversion (hdc/checked.h):
  // a huge value must not wrap to a small one. The fields' own ranges are checked by validate().
  try {
    return v.is_number_unsigned() ? checked_int<int>(v.get<uint64_t>(), f.c_str(), INT32_MIN, INT32_MAX, Status::Format)
                                  : checked_int<int>(v.get<int64_t>(), f.c_str(), INT32_MIN, INT32_MAX, Status::Format);
  } catch (const Error& e) {
    bad(e.what());
  }
}

double get_number(const json& obj, const char* sec, const char* key) {
  const json& v = obj.at(key);
  if (!v.is_number()) bad(std::string(sec) + "." + key + " must be a number, got " + v.dump());
  return v.get<double>();
}

std::string get_string(const json& obj, const char* sec, const char* key) {
  const json& v = obj.at(key);
  if (!v.is_string()) bad(std::string(sec) + "." + key + " must be a string, got " + v.dump());
  return v.get<std::string>();
}

// A string key that names one of two values; the error lists both names.
template <class E>
E get_choice(const json& obj, const char* sec, const char* key, const char* a, E value_a, const char* b, E value_b) {
  const std::string v = get_string(obj, sec, key);
  if (v == a) return value_a;
  if (v == b) return value_b;
  bad(std::string(sec) + "." + key + " must be \"" + a + "\" or \"" + b + "\", got \"" + v + "\"");
}

}  // namespace

void ModelConfig::validate() const {
  if (kind == ModelKind::Mlp) {
    check_range("model.obs_dim", obs_dim, 1, kMaxDim);
    check_range("model.action_dim", action_dim, 1, kMaxDim);
    check_range("model.obs_horizon", obs_horizon, 1, kMaxHorizon);
    check_range("model.hidden_dim", hidden_dim, 1, 4 * kMaxWidth);
    check_range("model.n_layers", n_layers, 1, kMaxLayers);
    if (action_horizon != 1) bad("model.action_horizon must be 1 for model.kind \"mlp\" (one action per tick)");
    if (!(dropout >= 0.0 && dropout < 1.0)) bad("model.dropout = " + std::to_string(dropout) + " must be in [0, 1)");
    return;
  }
  check_range("model.obs_dim", obs_dim, 1, kMaxDim);
  check_range("model.action_dim", action_dim, 1, kMaxDim);
  check_range("model.obs_horizon", obs_horizon, 1, kMaxHorizon);
  check_range("model.action_horizon", action_horizon, 1, kMaxHorizon);
  check_range("model.d_model", d_model, 4, kMaxWidth);
  check_range("model.n_heads", n_heads, 1, d_model);
  check_range("model.n_enc_layers", n_enc_layers, 1, kMaxLayers);
  check_range("model.n_dec_layers", n_dec_layers, 1, kMaxLayers);
  check_range("model.ffn_dim", ffn_dim, 1, 4 * kMaxWidth);
  if (d_model % 2 != 0) bad("model.d_model = " + std::to_string(d_model) + " must be even (sinusoidal embedding)");
  if (d_model % n_heads != 0)
    bad("model.d_model = " + std::to_string(d_model) + " is not divisible by model.n_heads = " +
        std::to_string(n_heads));
}

void HdcConfig::validate() const {
  model.validate();
  if (control_hz < 0.0 || !std::isfinite(control_hz)) bad("control_hz must be a positive number");
  if (model.kind == ModelKind::Mlp) return;  // no schedule, no inference keys
  try {
    NoiseSchedule s(schedule);
    (void)s;
  } catch (const Error& e) {
    bad(e.what());
  }
  const int n = schedule.num_levels, ta = model.action_horizon, e = inference.evals_per_tick;
  if (inference.sampler != Sampler::Streaming) {
    const int st = inference.steps;
    // Both samplers stride the N training levels by J = N / steps (ddpm: the posterior k -> k - J).
    if (st < 1 || st > n || n % st != 0)
      bad("inference.steps = " + std::to_string(st) + " must be in [1, " + std::to_string(n) +
          "] and divide schedule.num_levels = " + std::to_string(n) + " for inference.sampler \"" +
          (inference.sampler == Sampler::Ddpm ? "ddpm" : "ddim") + "\"");
    if (inference.execute < 1 || inference.execute > ta)
      bad("inference.execute = " + std::to_string(inference.execute) + " must be in [1, model.action_horizon = " +
          std::to_string(ta) + "]");
    return;
  }
  if (n % ta != 0)
    bad("schedule.num_levels = " + std::to_string(n) + " is not a multiple of model.action_horizon = " +
        std::to_string(ta));
  if (e < 1 || (n / ta) % e != 0)
    bad("inference.evals_per_tick = " + std::to_string(e) + " must be >= 1 and divide num_levels/action_horizon = " +
        std::to_string(n / ta));
}

int HdcConfig::calls_per_plan() const noexcept {
  if (model.kind == ModelKind::Mlp) return 0;
  return inference.sampler == Sampler::Streaming ? inference.evals_per_tick : inference.steps;
}

int HdcConfig::execute() const noexcept {
  if (model.kind == ModelKind::Mlp || inference.sampler == Sampler::Streaming) return 1;
  return inference.execute;
}

HdcConfig parse_hdc_config(const std::string& text) {
  // The JSON intake: not valid JSON, nesting deeper than kMaxJsonDepth and duplicate keys at any level
  // ("hdc.config: duplicate key \"sampling\" in \"inference\" at byte 812") are Format errors.
  const json j = parse_json(text, "hdc.config");
  if (!j.is_object()) bad("must be a JSON object");
  HdcConfig c;
  c.json = text;

  const json& m = section(j, "model");
  if (m.contains("kind")) {
    const std::string kind = get_string(m, "model", "kind");
    if (kind == "mlp")
      c.model.kind = ModelKind::Mlp;
    else if (kind != "dit")
      bad("model.kind must be \"dit\" or \"mlp\", got \"" + kind + "\"");
  }
  if (c.model.kind == ModelKind::Mlp) {
    exact_keys(m, "model", {"kind", "obs_dim", "action_dim", "obs_horizon", "hidden_dim", "n_layers"}, {"dropout"});
    c.model.obs_dim = get_int(m, "model", "obs_dim");
    c.model.action_dim = get_int(m, "model", "action_dim");
    c.model.obs_horizon = get_int(m, "model", "obs_horizon");
    c.model.action_horizon = 1;
    c.model.hidden_dim = get_int(m, "model", "hidden_dim");
    c.model.n_layers = get_int(m, "model", "n_layers");
    if (m.contains("dropout")) c.model.dropout = get_number(m, "model", "dropout");
    // A schedule would be silently meaningless: refuse it. "inference" may be absent or {}.
    if (j.contains("schedule"))
      bad("\"schedule\" is not allowed for model.kind \"mlp\" (the MLP has no noise schedule)");
    if (j.contains("inference")) {
      const json& inf = j.at("inference");
      if (!inf.is_object()) bad("\"inference\" must be an object");
      if (!inf.empty())
        bad("unknown key \"inference." + inf.begin().key() + "\" (model.kind \"mlp\" takes an empty inference section)");
    }
  } else {
    exact_keys(m, "model", {"obs_dim", "action_dim", "obs_horizon", "action_horizon", "d_model", "n_heads",
                            "n_enc_layers", "n_dec_layers", "ffn_dim", "prediction"}, {"kind"});
    c.model.obs_dim = get_int(m, "model", "obs_dim");
    c.model.action_dim = get_int(m, "model", "action_dim");
    c.model.obs_horizon = get_int(m, "model", "obs_horizon");
    c.model.action_horizon = get_int(m, "model", "action_horizon");
    c.model.d_model = get_int(m, "model", "d_model");
    c.model.n_heads = get_int(m, "model", "n_heads");
    c.model.n_enc_layers = get_int(m, "model", "n_enc_layers");
    c.model.n_dec_layers = get_int(m, "model", "n_dec_layers");
    c.model.ffn_dim = get_int(m, "model", "ffn_dim");
    c.model.prediction = get_choice(m, "model", "prediction", "x0", Prediction::X0, "epsilon", Prediction::Epsilon);

    const json& s = section(j, "schedule");
    exact_keys(s, "schedule", {"num_levels", "beta_schedule", "beta_start", "beta_end", "clip_sample"});
    c.schedule.num_levels = get_int(s, "schedule", "num_levels");
    c.schedule.beta_schedule = get_choice(s, "schedule", "beta_schedule", "linear", BetaSchedule::Linear,
                                         "squaredcos_cap_v2", BetaSchedule::SquaredCosCapV2);
    c.schedule.beta_start = get_number(s, "schedule", "beta_start");
    c.schedule.beta_end = get_number(s, "schedule", "beta_end");
    c.schedule.clip_sample = get_number(s, "schedule", "clip_sample");

    const json& inf = section(j, "inference");
    if (inf.contains("sampler")) {
      const std::string v = get_string(inf, "inference", "sampler");
      if (v == "ddpm")
        c.inference.sampler = Sampler::Ddpm;
      else if (v == "ddim")
        c.inference.sampler = Sampler::Ddim;
      else if (v != "streaming")
        bad("inference.sampler must be \"streaming\", \"ddpm\" or \"ddim\", got \"" + v + "\"");
    }
    if (c.inference.sampler == Sampler::Streaming) {
      exact_keys(inf, "inference", {"evals_per_tick", "primer"}, {"sampling", "sampler"});
      c.inference.evals_per_tick = get_int(inf, "inference", "evals_per_tick");
      c.inference.primer = get_choice(inf, "inference", "primer", "zero", Primer::Zero, "noise", Primer::Noise);
    } else {
      const std::string sampler = sampler_name(c.inference.sampler);
      for (const char* k : {"evals_per_tick", "primer"})
        if (inf.contains(k))
          bad(std::string("inference.") + k + " is a streaming key, not allowed with inference.sampler \"" + sampler +
              "\" (which takes sampler, steps, execute, sampling)");
      exact_keys(inf, "inference", {"sampler", "steps", "execute"}, {"sampling"});
      c.inference.steps = get_int(inf, "inference", "steps");
      c.inference.execute = get_int(inf, "inference", "execute");
    }
    if (inf.contains("sampling"))
      c.inference.sampling = get_choice(inf, "inference", "sampling", "stochastic", Sampling::Stochastic,
                                        "deterministic", Sampling::Deterministic);
  }

  if (j.contains("robot")) c.robot = get_string(j, "hdc.config", "robot");
  if (j.contains("control_hz")) {
    c.control_hz = get_number(j, "hdc.config", "control_hz");
    if (!(c.control_hz > 0.0)) bad("control_hz must be > 0, got " + j.at("control_hz").dump());
  }
  if (j.contains("observation")) {
    const json& o = j.at("observation");
    if (!o.is_object()) bad("\"observation\" must be an object");
    c.observation_json = o.dump();
    if (o.contains("goal")) c.observation_goal = get_string(o, "observation", "goal");
    for (auto [key, flag] : {std::pair<const char*, bool*>{"latency", &c.observation_terms.latency},
                             {"prev_action", &c.observation_terms.prev_action}}) {
      if (!o.contains(key)) continue;
      if (!o.at(key).is_boolean()) bad(std::string("observation.") + key + " must be true or false, got " + o.at(key).dump());
      *flag = o.at(key).get<bool>();
    }
  }
  c.validate();
  return c;
}

std::string to_json(const HdcConfig& c) {
  json j;
  if (c.model.kind == ModelKind::Mlp) {
    j["model"] = {{"kind", "mlp"},
                  {"obs_dim", c.model.obs_dim},
                  {"action_dim", c.model.action_dim},
                  {"obs_horizon", c.model.obs_horizon},
                  {"hidden_dim", c.model.hidden_dim},
                  {"n_layers", c.model.n_layers},
                  {"dropout", c.model.dropout}};
    j["inference"] = json::object();
  } else {
    j["model"] = {{"obs_dim", c.model.obs_dim},
                  {"action_dim", c.model.action_dim},
                  {"obs_horizon", c.model.obs_horizon},
                  {"action_horizon", c.model.action_horizon},
                  {"d_model", c.model.d_model},
                  {"n_heads", c.model.n_heads},
                  {"n_enc_layers", c.model.n_enc_layers},
                  {"n_dec_layers", c.model.n_dec_layers},
                  {"ffn_dim", c.model.ffn_dim},
                  {"prediction", prediction_name(c.model.prediction)}};
    j["schedule"] = {{"num_levels", c.schedule.num_levels},
                     {"beta_schedule", beta_schedule_name(c.schedule.beta_schedule)},
                     {"beta_start", c.schedule.beta_start},
                     {"beta_end", c.schedule.beta_end},
                     {"clip_sample", c.schedule.clip_sample}};
    if (c.inference.sampler == Sampler::Streaming)
      j["inference"] = {{"evals_per_tick", c.inference.evals_per_tick}, {"primer", primer_name(c.inference.primer)},
                        {"sampling", sampling_name(c.inference.sampling)}};
    else
      j["inference"] = {{"sampler", sampler_name(c.inference.sampler)}, {"steps", c.inference.steps},
                        {"execute", c.inference.execute}, {"sampling", sampling_name(c.inference.sampling)}};
  }
  if (!c.robot.empty()) j["robot"] = c.robot;
  if (c.control_hz > 0.0) j["control_hz"] = c.control_hz;
  if (!c.observation_json.empty()) j["observation"] = parse_json(c.observation_json, "hdc.config observation");
  return j.dump();
}

}  // namespace hdc
