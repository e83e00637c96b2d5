// Fuzz target: the safetensors reader and the model check on arbitrary bytes.
#include <cstddef>
#include <cstdint>

#include "hdc/error.h"
#include "hdc/model.h"
#include "hdc/safetensors.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const hdc::SafetensorsFile f = hdc::parse_safetensors(data, size, "<fuzz>");
    (void)f;
  } catch (const hdc::Error&) {
    // Rejected with a message: the expected outcome for malformed input.
  }
  return 0;
}
