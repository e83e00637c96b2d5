// hdc/model.h — an HDC model: weights + hdc.config + noise schedule. Immutable once loaded;
// share one Model between threads and controllers (MuJoCo's mjModel/mjData split: the
// per-robot mutable state is hdc::Controller, the per-call scratch is hdc::DiTWorkspace).
//
// Kinds (docs/design.md, "Baselines"): model.kind "dit" (the DiT, dit(); its sampler is
// inference.sampler: streaming, ddpm or ddim) or "mlp" (the single-step MLP, mlp(); no
// schedule). hdc::Controller runs every kind through the same reset/step calls.
//
// Loading treats the file as untrusted: the safetensors rules (safetensors.h), then the model
// check — hdc.config present and valid, every expected tensor present with its shape, nothing
// unexpected, every value finite, std > 0 — each failure an hdc::Error naming the tensor or field.
#pragma once

#include <map>
#include <memory>
#include <string>

#include "hdc/dit.h"
#include "hdc/mlp.h"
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
  ModelKind kind() const noexcept { return config_.model.kind; }
  Sampler sampler() const noexcept { return config_.inference.sampler; }  // meaningful for kind DiT
  // Denoiser calls of one plan (streaming: E, one plan per tick; ddpm / ddim: steps; mlp: 0)
  // and the actions each plan gives (streaming, mlp: 1; ddpm / ddim: inference.execute).
  int calls_per_plan() const noexcept { return config_.calls_per_plan(); }
  int execute() const noexcept { return config_.execute(); }
  // The noise schedule (kind DiT; an MLP's is the default schedule, unused).
  const NoiseSchedule& schedule() const noexcept { return schedule_; }
  // The network. Precondition: kind() == DiT for dit(), kind() == Mlp for mlp().
  bool has_dit() const noexcept { return dit_ != nullptr; }
  const DiT& dit() const noexcept { return *dit_; }
  const Mlp& mlp() const noexcept { return *mlp_; }
  Kernel kernel() const noexcept { return dit_ ? dit_->kernel() : mlp_->kernel(); }
  // Normalization statistics (norm.*) of either kind, unpadded.
  const float* obs_mean() const noexcept { return dit_ ? dit_->obs_mean() : mlp_->obs_mean(); }
  const float* obs_std() const noexcept { return dit_ ? dit_->obs_std() : mlp_->obs_std(); }
  const float* act_mean() const noexcept { return dit_ ? dit_->act_mean() : mlp_->act_mean(); }
  const float* act_std() const noexcept { return dit_ ? dit_->act_std() : mlp_->act_std(); }
  const std::map<std::string, std::string>& metadata() const noexcept { return metadata_; }
  int64_t num_params() const noexcept { return dit_ ? dit_->num_params() : mlp_->num_params(); }
  // Heap bytes held by the model (weight arena + level table + bookkeeping estimate).
  size_t memory_bytes() const noexcept;

 private:
  HdcConfig config_;
  NoiseSchedule schedule_;
  std::unique_ptr<DiT> dit_;  // kind DiT
  std::unique_ptr<Mlp> mlp_;  // kind Mlp
  std::map<std::string, std::string> metadata_;
};

// The model check alone (used by Model; exposed for tools that only validate files).
void check_model_tensors(const HdcConfig& config, const std::map<std::string, Tensor>& tensors,
                         const std::string& source);

}  // namespace hdc
