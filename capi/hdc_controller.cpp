// C API: the streaming controller.
#include <memory>

#include "capi_internal.h"
#include "hdc/controller.h"
#include "hdc_model_internal.h"

struct hdc_controller {
  hdc::Controller controller;
};

namespace {

hdc_status step_status(hdc::Status s, const char* fn) noexcept {
  switch (s) {
    case hdc::Status::Ok: return HDC_OK;
    case hdc::Status::NonFinite:
      return hdc::capi::fail(HDC_E_NONFINITE, std::string(fn) + ": obs has a non-finite value (state unchanged)");
    case hdc::Status::State:
      return hdc::capi::fail(HDC_E_STATE, std::string(fn) + ": call hdc_controller_reset first");
    default: return hdc::capi::fail(hdc::capi::to_c(s), std::string(fn) + ": " + hdc::status_name(s));
  }
}

}  // namespace

extern "C" {

void hdc_controller_default_params(hdc_controller_params* params) {
  if (!params) return;
  params->seed = 0;
  params->evals_per_tick = 0;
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
  HDC_CHECK_ARG(obs && action, fn, "obs or action is NULL");
  return step_status(controller->controller.step(obs, action), fn);
}

}  // extern "C"
