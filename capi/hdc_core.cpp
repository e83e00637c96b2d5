// C API: version, statuses, last error.
#include "capi_internal.h"
#include "hdc/version.h"

namespace {
thread_local std::string g_last_error;
}

namespace hdc::capi {

hdc_status fail(hdc_status s, const std::string& message) noexcept {
  try {
    g_last_error = message;
  } catch (...) {
    // Keep the previous message rather than throw; the status still tells the caller.
  }
  return s;
}

hdc_status fail(hdc_status s, const char* message) noexcept { return fail(s, std::string(message)); }

}  // namespace hdc::capi

#define HDC_STR2(x) #x
#define HDC_STR(x) HDC_STR2(x)
static_assert(sizeof(HDC_STR(HDC_VERSION_MAJOR) "." HDC_STR(HDC_VERSION_MINOR) "." HDC_STR(HDC_VERSION_PATCH)) ==
                  sizeof(HDC_VERSION_STRING),
              "hdc.h version macros and hdc/version.h disagree");

extern "C" {

const char* hdc_version(void) {
  return hdc::version();
}

const char* hdc_status_str(hdc_status s) {
  const int v = hdc::capi::enum_value(s);
  switch (v) {
    case HDC_OK:
    case HDC_E_INVALID_ARGUMENT:
    case HDC_E_IO:
    case HDC_E_FORMAT:
    case HDC_E_SHAPE:
    case HDC_E_NONFINITE:
    case HDC_E_STATE:
    case HDC_E_INTERNAL:
      return hdc::status_name(static_cast<hdc::Status>(v));
  }
  return "unknown status";
}

const char* hdc_last_error(void) { return g_last_error.c_str(); }

}  // extern "C"
