// Fuzz target: the hdc.config JSON parser and validator.
#include <cstddef>
#include <cstdint>
#include <string>

#include "hdc/error.h"
#include "hdc/model_config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const hdc::HdcConfig c = hdc::parse_hdc_config(std::string(reinterpret_cast<const char*>(data), size));
    (void)c;
  } catch (const hdc::Error&) {
  }
  return 0;
}
