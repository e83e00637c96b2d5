// The C API's model handle, shared by hdc_model.cpp and hdc_controller.cpp (not installed).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hdc/model.h"

struct hdc_model {
  std::shared_ptr<const hdc::Model> model;
  uint64_t serial = 0;  // unique per loaded model (thread-local workspace cache key)
  std::string source;   // the file it was loaded from (names it in errors)
  // hdc.config "observation.joints", read once at load for hdc_model_joint_name (the core keeps
  // the observation section as JSON text). joints_error: why the list is unusable ("" if it is
  // fine or absent); hdc_model_joint_name reports it as HDC_E_FORMAT.
  std::vector<std::string> joints;
  std::string joints_error;
};

namespace hdc {
// Levels are copied to int on the stack in hdc_model_forward; T_a beyond this is refused.
constexpr int kMaxCapiHorizon = 1024;
}  // namespace hdc
