// hdc/model.h — an HDC model: weights + hdc.config + noise schedule. Immutable once loaded;
// share one Model between threads and controllers (MuJoCo's mjModel/mjData split: the
// per-robot mutable state is hdc::Controller, the per-call scratch is hdc::DiTWorkspace).
//
// Loading treats the file as untrusted: the safetensors rules (safetensors.h), then the model
// check — hdc.config present and valid, every expected tensor present with its shape, nothing
// unexpected, every value finite, std > 0 — each failure an hdc::Error naming the tensor or field.
#pragma once

#include <map>
#include <memory>
#include <string>

#include "hdc/dit.h"
#include "hdc/model_config.h"
#include "hdc/safetensors.h"
#include "hdc/schedule.h"

namespace hdc {

class Model {
 public:
  // Reads and checks a .safetensors model file.
  static std::shared_ptr<const Model> load(const std::string& path, Kernel kernel = Kernel::Auto);
  // Checks an already parsed file; `source` names it in messages.
  static std::shared_ptr<const Model> from_file(const SafetensorsFile& file, const std::string& source,
                                                Kernel kernel = Kernel::Auto);

  Model(const HdcConfig& config, const std::map<std::string, Tensor>& tensors, const std::string& source,
        Kernel kernel = Kernel::Auto);

  const HdcConfig& config() const noexcept { return config_; }
  const ModelConfig& model_config() const noexcept { return config_.model; }
  const NoiseSchedule& schedule() const noexcept { return schedule_; }
  const DiT& dit() const noexcept { return dit_; }
  const std::map<std::string, std::string>& metadata() const noexcept { return metadata_; }
  int64_t num_params() const noexcept { return dit_.num_params(); }
  // Heap bytes held by the model (weight arena + level table + bookkeeping estimate).
  size_t memory_bytes() const noexcept;

 private:
  HdcConfig config_;
  NoiseSchedule schedule_;
  DiT dit_;
  std::map<std::string, std::string> metadata_;
};

// The model check alone (used by Model; exposed for tools that only validate files).
void check_model_tensors(const HdcConfig& config, const std::map<std::string, Tensor>& tensors,
                         const std::string& source);

}  // namespace hdc
