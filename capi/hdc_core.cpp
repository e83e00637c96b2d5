// C API: version, statuses, last error.
#include "capi_internal.h"
#include "hdc/version.h"

#include <algorithm>
#include <atomic>
#include <cstring>

namespace {

thread_local char g_last_error[HDC_ERROR_MAX] = "";

// Lock-free so that a failing hdc_controller_step never takes a lock. The pair is not
// updated atomically as a whole: install the callback before control threads start.
std::atomic<hdc_log_fn> g_log_fn{nullptr};
std::atomic<void*> g_log_user{nullptr};

void emit(hdc_log_level level, const char* message) noexcept {
  if (hdc_log_fn fn = g_log_fn.load(std::memory_order_acquire)) fn(level, message, g_log_user.load(std::memory_order_acquire));
}

}  // namespace

namespace hdc::capi {

hdc_status fail(hdc_status s, const char* message) noexcept {
  std::strncpy(g_last_error, message ? message : "", HDC_ERROR_MAX - 1);
  g_last_error[HDC_ERROR_MAX - 1] = '\0';
  emit(HDC_LOG_ERROR, g_last_error);
  return s;
}

hdc_status fail(hdc_status s, const char* fn, const char* message) noexcept {
  // Both parts are copied with explicit bounds: no formatting, no allocation.
  const size_t n = std::min(std::strlen(fn ? fn : ""), static_cast<size_t>(HDC_ERROR_MAX - 3));
  std::memcpy(g_last_error, fn ? fn : "", n);
  std::memcpy(g_last_error + n, ": ", 2);
  std::strncpy(g_last_error + n + 2, message ? message : "", HDC_ERROR_MAX - n - 3);
  g_last_error[HDC_ERROR_MAX - 1] = '\0';
  emit(HDC_LOG_ERROR, g_last_error);
  return s;
}

hdc_status fail(hdc_status s, const std::string& message) noexcept { return fail(s, message.c_str()); }

void warn(const char* message) noexcept { emit(HDC_LOG_WARNING, message); }

}  // namespace hdc::capi

#define HDC_STR2(x) #x
#define HDC_STR(x) HDC_STR2(x)
namespace {
constexpr bool same_text(const char* a, const char* b) { return *a == *b && (*a == '\0' || same_text(a + 1, b + 1)); }
}  // namespace
// hdc.h's macros (what C programs compile against) and what hdc_version() returns; both are
// checked against CMake's project version by cmake/hdc_version.cmake.
static_assert(same_text(HDC_STR(HDC_VERSION_MAJOR) "." HDC_STR(HDC_VERSION_MINOR) "." HDC_STR(HDC_VERSION_PATCH),
                        HDC_VERSION_STRING),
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

const char* hdc_last_error(void) { return g_last_error; }

void hdc_log_set(hdc_log_fn callback, void* user_data) {
  g_log_fn.store(nullptr, std::memory_order_release);
  g_log_user.store(user_data, std::memory_order_release);
  g_log_fn.store(callback, std::memory_order_release);
}

}  // extern "C"
