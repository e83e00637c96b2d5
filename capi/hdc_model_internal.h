// The C API's model handle, shared by hdc_model.cpp and hdc_controller.cpp (not installed).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "hdc/model.h"

struct hdc_model {
  std::shared_ptr<const hdc::Model> model;
  uint64_t serial = 0;  // unique per loaded model (thread-local workspace cache key)
  std::string source;   // the file it was loaded from (names it in errors)
};

namespace hdc {
// Levels are copied to int on the stack in hdc_model_forward; T_a beyond this is refused.
constexpr int kMaxCapiHorizon = 1024;
}  // namespace hdc
