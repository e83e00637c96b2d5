// C API: the controller (every model kind: streaming, ddpm / ddim, MLP).
#include <memory>

#include "capi_internal.h"
#include "hdc/controller.h"
#include "hdc_model_internal.h"

struct hdc_controller {
  hdc::Controller controller;
};

namespace {

// Static messages through the allocation-free fail(): these are hdc_controller_step's fault paths.
hdc_status step_status(hdc::Status s, const char* fn) noexcept {
  switch (s) {
    case hdc::Status::Ok: return HDC_OK;
    case hdc::Status::NonFinite:
      return hdc::capi::fail(HDC_E_NONFINITE, fn, "obs has a non-finite value (NaN/Inf, or a normalization "
                                                  "overflow); state unchanged, the safe action was written");
    case hdc::Status::State:
      return hdc::capi::fail(HDC_E_STATE, fn, "not primed: call hdc_controller_reset first (the safe action was written)");
    case hdc::Status::Internal:
      return hdc::capi::fail(HDC_E_INTERNAL, fn, "the network output was not finite; the controller needs "
                                                 "hdc_controller_reset (the safe action was written)");
    default: return hdc::capi::fail(hdc::capi::to_c(s), fn, hdc::status_name(s));
  }
}

}  // namespace

extern "C" {

void hdc_controller_default_params(hdc_controller_params* params) {
  if (!params) return;
  const hdc::ControllerParams defaults;  // one source for the defaults of both APIs
  params->seed = defaults.seed;
  params->evals_per_tick = defaults.evals_per_tick;
  params->obs_clip = defaults.obs_clip;
  params->action_clip = defaults.action_clip;
}

hdc_status hdc_controller_create(const hdc_model* model, const hdc_controller_params* params, hdc_controller** out) {
  static const char* fn = "hdc_controller_create";
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = nullptr;
  HDC_CHECK_ARG(model, fn, "model is NULL");
  return hdc::capi::guarded(fn, [&] {
    hdc::ControllerParams p;
    if (params) {
      p.seed = params->seed;
      p.evals_per_tick = params->evals_per_tick;
      p.obs_clip = params->obs_clip;
      p.action_clip = params->action_clip;
    }
    *out = new hdc_controller{hdc::Controller(model->model, p)};
    return HDC_OK;
  });
}

void hdc_controller_free(hdc_controller* controller) { delete controller; }

hdc_status hdc_controller_reset(hdc_controller* controller, const float* obs) {
  static const char* fn = "hdc_controller_reset";
  HDC_CHECK_ARG(controller, fn, "controller is NULL");
  HDC_CHECK_ARG(obs, fn, "obs is NULL");
  return step_status(controller->controller.reset(obs), fn);
}

hdc_status hdc_controller_step(hdc_controller* controller, const float* obs, float* action) {
  static const char* fn = "hdc_controller_step";
  HDC_CHECK_ARG(controller, fn, "controller is NULL");
  HDC_CHECK_ARG(action, fn, "action is NULL");
  if (!obs) {  // a missing observation is a fault like any other: hold the safe action
    controller->controller.write_safe_action(action);
    return hdc::capi::fail_arg(fn, "obs is NULL (the safe action was written)");
  }
  return step_status(controller->controller.step(obs, action), fn);
}

hdc_status hdc_controller_faults_get(const hdc_controller* controller, hdc_controller_faults* out) {
  static const char* fn = "hdc_controller_faults_get";
  HDC_CHECK_ARG(controller, fn, "controller is NULL");
  HDC_CHECK_ARG(out, fn, "out is NULL");
  const hdc::ControllerFaults& f = controller->controller.faults();
  out->nonfinite_obs = f.nonfinite_obs;
  out->not_primed = f.not_primed;
  out->nonfinite_actions = f.nonfinite_actions;
  out->clipped_obs = f.clipped_obs;
  out->clipped_actions = f.clipped_actions;
  return HDC_OK;
}

hdc_status hdc_controller_denoiser_calls(const hdc_controller* controller, uint64_t* calls, uint64_t* ticks) {
  static const char* fn = "hdc_controller_denoiser_calls";
  HDC_CHECK_ARG(controller, fn, "controller is NULL");
  if (calls) *calls = controller->controller.denoiser_calls();
  if (ticks) *ticks = controller->controller.ticks();
  return HDC_OK;
}

}  // extern "C"
