// C API: model loading, info and the raw network forward.
#include <atomic>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "capi_internal.h"
#include "hdc/json_intake.h"
#include "hdc/model.h"
#include "hdc_model_internal.h"

namespace {

std::atomic<uint64_t> g_next_serial{1};

// hdc_model_forward runs on a shared model from any thread: each thread keeps one workspace,
// rebuilt only when it sees a different model (serials are never reused, addresses may be).
struct ThreadWorkspace {
  uint64_t serial = 0;
  std::unique_ptr<hdc::DiTWorkspace> ws;
};
thread_local ThreadWorkspace t_ws;

// hdc.config "observation.joints" into m.joints. The core checks the list only against a robot
// spec (hdc/compat.h), so a file may hold anything there: a list that is not strings is kept as
// an error for hdc_model_joint_name instead of failing the load. The text was checked by the
// JSON intake when the config was parsed; check_json again before parsing it here.
void read_joints(hdc_model& m) {
  const std::string& text = m.model->config().observation_json;
  if (text.empty()) return;
  hdc::check_json(text, m.source + ": hdc.config observation");
  const nlohmann::json o = nlohmann::json::parse(text);
  if (!o.is_object() || !o.contains("joints")) return;
  const nlohmann::json& j = o.at("joints");
  const auto bad = [&](const std::string& why) {
    m.joints.clear();
    m.joints_error = "weights '" + m.source + "': hdc.config \"observation.joints\" " + why;
  };
  if (!j.is_array()) return bad("is not a list");
  for (size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_string()) return bad("[" + std::to_string(i) + "] is not a string");
    m.joints.push_back(j[i].get<std::string>());
  }
}

}  // namespace

extern "C" {

hdc_status hdc_model_load(const char* path, hdc_model** out) {
  static const char* fn = "hdc_model_load";
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = nullptr;
  HDC_CHECK_ARG(path, fn, "path is NULL");
  return hdc::capi::guarded(fn, [&] {
    auto m = std::make_unique<hdc_model>();
    m->model = hdc::Model::load(path);
    m->source = path;
    m->serial = g_next_serial.fetch_add(1);
    read_joints(*m);
    *out = m.release();
    return HDC_OK;
  });
}

void hdc_model_free(hdc_model* model) { delete model; }

hdc_status hdc_model_info_get(const hdc_model* model, hdc_model_info* out) {
  static const char* fn = "hdc_model_info_get";
  HDC_CHECK_ARG(model, fn, "model is NULL");
  HDC_CHECK_ARG(out, fn, "out is NULL");
  const hdc::HdcConfig& c = model->model->config();
  out->obs_dim = c.model.obs_dim;
  out->action_dim = c.model.action_dim;
  out->obs_horizon = c.model.obs_horizon;
  out->action_horizon = c.model.action_horizon;
  const bool dit = c.model.kind == hdc::ModelKind::DiT;
  out->num_levels = dit ? c.schedule.num_levels : 0;
  out->evals_per_tick = dit && c.inference.sampler == hdc::Sampler::Streaming ? c.inference.evals_per_tick : 0;
  out->num_params = model->model->num_params();
  return HDC_OK;
}

// ---- model metadata: hdc.config "robot", "control_hz", "observation"; no allocation on success ----

hdc_status hdc_model_robot_name(const hdc_model* model, const char** out) {
  static const char* fn = "hdc_model_robot_name";
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = nullptr;
  HDC_CHECK_ARG(model, fn, "model is NULL");
  *out = model->model->config().robot.c_str();
  return HDC_OK;
}

hdc_status hdc_model_control_hz(const hdc_model* model, double* out) {
  static const char* fn = "hdc_model_control_hz";
  HDC_CHECK_ARG(model, fn, "model is NULL");
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = model->model->config().control_hz;
  return HDC_OK;
}

hdc_status hdc_model_goal(const hdc_model* model, hdc_body_set* out) {
  static const char* fn = "hdc_model_goal";
  HDC_CHECK_ARG(model, fn, "model is NULL");
  HDC_CHECK_ARG(out, fn, "out is NULL");
  const std::string& goal = model->model->config().observation_goal;
  if (goal == "3point") {
    *out = HDC_BODIES_3POINT;
  } else if (goal == "full") {
    *out = HDC_BODIES_FULL;
  } else {
    return hdc::capi::guarded(fn, [&] {
      return hdc::capi::fail(HDC_E_FORMAT, std::string(fn) + ": weights '" + model->source + "': hdc.config " +
                                               (goal.empty() ? std::string("has no \"observation.goal\"")
                                                             : "\"observation.goal\" is '" + goal +
                                                                   "' (expected 3point or full)"));
    });
  }
  return HDC_OK;
}

int32_t hdc_model_num_joints(const hdc_model* model) {
  return model ? static_cast<int32_t>(model->joints.size()) : 0;
}

hdc_status hdc_model_joint_name(const hdc_model* model, int32_t joint, const char** out) {
  static const char* fn = "hdc_model_joint_name";
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = nullptr;
  HDC_CHECK_ARG(model, fn, "model is NULL");
  if (!model->joints_error.empty()) return hdc::capi::fail(HDC_E_FORMAT, fn, model->joints_error.c_str());
  const int n = static_cast<int>(model->joints.size());
  if (joint < 0 || joint >= n) return hdc::capi::index_error(fn, "joint", joint, n);
  *out = model->joints[static_cast<size_t>(joint)].c_str();
  return HDC_OK;
}

hdc_status hdc_model_obs_terms(const hdc_model* model, uint32_t* out) {
  static const char* fn = "hdc_model_obs_terms";
  HDC_CHECK_ARG(model, fn, "model is NULL");
  HDC_CHECK_ARG(out, fn, "out is NULL");
  const hdc::ObservationTerms& t = model->model->config().observation_terms;
  *out = (t.latency ? HDC_OBS_TERM_LATENCY : 0u) | (t.prev_action ? HDC_OBS_TERM_PREV_ACTION : 0u);
  return HDC_OK;
}

// ---- model kind and sampler (docs/design.md, "Baselines") ----

hdc_status hdc_model_kind(const hdc_model* model, const char** out) {
  static const char* fn = "hdc_model_kind";
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = nullptr;
  HDC_CHECK_ARG(model, fn, "model is NULL");
  *out = hdc::model_kind_name(model->model->kind());
  return HDC_OK;
}

hdc_status hdc_model_sampler(const hdc_model* model, const char** out) {
  static const char* fn = "hdc_model_sampler";
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = nullptr;
  HDC_CHECK_ARG(model, fn, "model is NULL");
  *out = model->model->kind() == hdc::ModelKind::Mlp ? "" : hdc::sampler_name(model->model->sampler());
  return HDC_OK;
}

hdc_status hdc_model_calls_per_plan(const hdc_model* model, int32_t* out) {
  static const char* fn = "hdc_model_calls_per_plan";
  HDC_CHECK_ARG(model, fn, "model is NULL");
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = model->model->calls_per_plan();
  return HDC_OK;
}

hdc_status hdc_model_execute(const hdc_model* model, int32_t* out) {
  static const char* fn = "hdc_model_execute";
  HDC_CHECK_ARG(model, fn, "model is NULL");
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = model->model->execute();
  return HDC_OK;
}

hdc_status hdc_model_forward(const hdc_model* model, const float* obs, const float* noisy, const int32_t* levels,
                             float* out) {
  static const char* fn = "hdc_model_forward";
  HDC_CHECK_ARG(model, fn, "model is NULL");
  HDC_CHECK_ARG(obs, fn, "obs is NULL");
  HDC_CHECK_ARG(noisy, fn, "noisy is NULL");
  HDC_CHECK_ARG(levels, fn, "levels is NULL");
  HDC_CHECK_ARG(out, fn, "out is NULL");
  if (model->model->kind() != hdc::ModelKind::DiT)
    return hdc::capi::fail(HDC_E_INVALID_ARGUMENT, fn,
                           "the model is an MLP (model.kind \"mlp\"): hdc_model_forward runs the DiT denoiser");
  return hdc::capi::guarded(fn, [&] {
    const hdc::Model& m = *model->model;
    const hdc::ModelConfig& c = m.model_config();
    const int n = m.schedule().num_levels();
    int lv[hdc::kMaxCapiHorizon];
    if (c.action_horizon > hdc::kMaxCapiHorizon)
      return hdc::capi::fail(HDC_E_INTERNAL, std::string(fn) + ": action_horizon too large for the C API");
    for (int i = 0; i < c.action_horizon; ++i) {
      if (levels[i] < 0 || levels[i] > n)
        return hdc::capi::fail(HDC_E_INVALID_ARGUMENT, std::string(fn) + ": levels[" + std::to_string(i) + "] = " +
                                                           std::to_string(levels[i]) + " is outside [0, " +
                                                           std::to_string(n) + "]");
      lv[i] = levels[i];
    }
    const int no = c.obs_horizon * c.obs_dim, na = c.action_horizon * c.action_dim;
    for (int i = 0; i < no; ++i)
      if (!std::isfinite(obs[i]))
        return hdc::capi::fail(HDC_E_NONFINITE, std::string(fn) + ": obs[" + std::to_string(i) + "] is not finite");
    for (int i = 0; i < na; ++i)
      if (!std::isfinite(noisy[i]))
        return hdc::capi::fail(HDC_E_NONFINITE, std::string(fn) + ": noisy[" + std::to_string(i) + "] is not finite");
    if (t_ws.serial != model->serial || !t_ws.ws) {
      t_ws.ws = std::make_unique<hdc::DiTWorkspace>(m.dit());
      t_ws.serial = model->serial;
    }
    m.dit().forward(obs, noisy, lv, out, *t_ws.ws);
    // Finite inputs of absurd size (±FLT_MAX) overflow inside the network: they are not refused
    // by a range (what is absurd depends on the model's normalization), the non-finite output
    // is reported instead. out is written either way.
    for (int i = 0; i < na; ++i)
      if (!std::isfinite(out[i]))
        return hdc::capi::fail(HDC_E_NONFINITE, std::string(fn) + ": out[" + std::to_string(i) +
                                                    "] is not finite (the inputs overflow the network)");
    return HDC_OK;
  });
}

}  // extern "C"
