// C API: noise schedule queries.
#include "capi_internal.h"
#include "hdc/schedule.h"

namespace {

hdc::NoiseSchedule make_schedule(const hdc_schedule_params& p) {
  hdc::ScheduleConfig c;
  c.num_levels = p.num_levels;
  const int kind = hdc::capi::enum_value(p.beta_schedule);
  if (kind == HDC_BETA_LINEAR)
    c.beta_schedule = hdc::BetaSchedule::Linear;
  else if (kind == HDC_BETA_SQUAREDCOS_CAP_V2)
    c.beta_schedule = hdc::BetaSchedule::SquaredCosCapV2;
  else
    throw hdc::Error(hdc::Status::InvalidArgument,
                     "params->beta_schedule = " + std::to_string(kind) + " is not a hdc_beta_schedule");
  c.beta_start = p.beta_start;
  c.beta_end = p.beta_end;
  return hdc::NoiseSchedule(c);
}

}  // namespace

extern "C" {

hdc_status hdc_schedule_alpha_bar(const hdc_schedule_params* params, int32_t level, double* out) {
  static const char* fn = "hdc_schedule_alpha_bar";
  HDC_CHECK_ARG(params, fn, "params is NULL");
  HDC_CHECK_ARG(out, fn, "out is NULL");
  return hdc::capi::guarded(fn, [&] {
    const hdc::NoiseSchedule s = make_schedule(*params);
    if (!s.valid_level(level))
      return hdc::capi::fail(HDC_E_INVALID_ARGUMENT, std::string(fn) + ": level " + std::to_string(level) +
                                                         " is outside [0, " + std::to_string(s.num_levels()) + "]");
    *out = s.alpha_bar(level);
    return HDC_OK;
  });
}

hdc_status hdc_schedule_posterior(const hdc_schedule_params* params, int32_t from, int32_t to, double* c_x0,
                                  double* c_xt, double* sigma) {
  static const char* fn = "hdc_schedule_posterior";
  HDC_CHECK_ARG(params, fn, "params is NULL");
  HDC_CHECK_ARG(c_x0, fn, "c_x0 is NULL");
  HDC_CHECK_ARG(c_xt, fn, "c_xt is NULL");
  HDC_CHECK_ARG(sigma, fn, "sigma is NULL");
  return hdc::capi::guarded(fn, [&] {
    const hdc::Posterior p = make_schedule(*params).posterior(from, to);
    *c_x0 = p.c_x0;
    *c_xt = p.c_xt;
    *sigma = p.sigma;
    return HDC_OK;
  });
}

}  // extern "C"
