// The C API of hdc/data_path.h.
#include <cstring>
#include <string>

#include "capi_internal.h"
#include "hdc/data_path.h"

extern "C" hdc_status hdc_data_path(const char* relative, char* out, size_t out_size) {
  static const char* fn = "hdc_data_path";
  HDC_CHECK_ARG(relative, fn, "relative is NULL");
  HDC_CHECK_ARG(out, fn, "out is NULL");
  return hdc::capi::guarded(fn, [&] {
    const std::string path = hdc::data_path(relative);
    if (path.size() + 1 > out_size)
      return hdc::capi::fail_arg(fn, "out_size = " + std::to_string(out_size) + " is too small for '" + path + "' (" +
                                         std::to_string(path.size() + 1) + " bytes)");
    std::memcpy(out, path.c_str(), path.size() + 1);
    return HDC_OK;
  });
}
