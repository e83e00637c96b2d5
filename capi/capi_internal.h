// capi_internal.h — shared helpers of the C API implementation files (not installed).
#pragma once

#include <cstdio>
#include <cstring>
#include <exception>
#include <new>
#include <string>

#include "hdc.h"
#include "hdc/error.h"

namespace hdc::capi {

// Records the message for hdc_last_error() (fixed per-thread buffer, no allocation), passes it
// to the log callback, and returns the status.
hdc_status fail(hdc_status s, const std::string& message) noexcept;
hdc_status fail(hdc_status s, const char* message) noexcept;
// "fn: message" without building a std::string: the allocation-free form for hot paths
// (hdc_controller_step's NULL and fault paths).
hdc_status fail(hdc_status s, const char* fn, const char* message) noexcept;
// A library warning for the log callback (no-op without one).
void warn(const char* message) noexcept;

inline hdc_status to_c(Status s) noexcept { return static_cast<hdc_status>(static_cast<int>(s)); }

// The integer value of a C enum argument. A C caller may pass any int; loading an
// out-of-range value as the C++ enum type is undefined, so read the bytes as int.
template <class E>
int enum_value(const E& e) noexcept {
  static_assert(sizeof(E) == sizeof(int), "C enums are int-sized");
  int v;
  std::memcpy(&v, &e, sizeof v);
  return v;
}

// Runs f() and turns every exception into a status + message: nothing crosses the boundary.
template <class F>
hdc_status guarded(const char* fn, F&& f) noexcept {
  try {
    return f();
  } catch (const Error& e) {
    return fail(to_c(e.status()), std::string(fn) + ": " + e.what());
  } catch (const std::bad_alloc&) {
    return fail(HDC_E_INTERNAL, std::string(fn) + ": out of memory");
  } catch (const std::exception& e) {
    return fail(HDC_E_INTERNAL, std::string(fn) + ": " + e.what());
  } catch (...) {
    return fail(HDC_E_INTERNAL, std::string(fn) + ": unknown exception");
  }
}

// A string-literal msg goes through the allocation-free fail(s, fn, msg).
inline hdc_status fail_arg(const char* fn, const char* msg) noexcept { return fail(HDC_E_INVALID_ARGUMENT, fn, msg); }
inline hdc_status fail_arg(const char* fn, const std::string& msg) noexcept {
  return fail(HDC_E_INVALID_ARGUMENT, fn, msg.c_str());
}

// An index argument outside [0, n): HDC_E_INVALID_ARGUMENT, "fn: joint = 19 is outside [0, 19)"
// (+ " in the <of> set" when `of` is given). Formatted on the stack: no allocation.
inline hdc_status index_error(const char* fn, const char* arg, long long index, int n, const char* of = nullptr) noexcept {
  char msg[160];
  std::snprintf(msg, sizeof msg, "%s = %lld is outside [0, %d)%s%s%s", arg, index, n, of ? " in the " : "",
                of ? of : "", of ? " set" : "");
  return fail(HDC_E_INVALID_ARGUMENT, fn, msg);
}

#define HDC_CHECK_ARG(cond, fn, msg) \
  do {                               \
    if (!(cond)) return ::hdc::capi::fail_arg(fn, msg); \
  } while (0)

}  // namespace hdc::capi
