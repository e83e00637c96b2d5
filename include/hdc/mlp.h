// hdc/mlp.h — the single-step MLP baseline (docs/design.md, "Baselines"), float32 arithmetic.
//
//   h_0     = the normalized history [T_o*obs_dim], oldest frame first
//   h_{i+1} = relu(layers.i(h_i))            i = 0 .. n_layers-1   [hidden_dim]
//   out     = layers.{n_layers}(h_{n_layers})                        [action_dim], normalized
//
// Tensors layers.{i}.weight [out, in] / layers.{i}.bias [out] for i = 0..n_layers, plus
// norm.obs_mean / obs_std / act_mean / act_std. The layers are packed and run like the DiT's
// (src/dit_impl.h: the same 64-byte-aligned arenas, panel layout and linear kernels), so BF16
// and INT8 weight-only files work as for the DiT. forward() never allocates and never throws;
// its activations live in an MlpWorkspace sized at construction.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hdc/dit.h"  // Kernel, TensorSpec
#include "hdc/model_config.h"
#include "hdc/safetensors.h"

namespace hdc {

// The tensor names and shapes of an MLP config (kind Mlp), layers first, norm.* last.
// expected_tensors() (dit.h) returns this for kind Mlp.
std::vector<TensorSpec> mlp_expected_tensors(const ModelConfig& config);

namespace detail {
struct MlpImpl;
struct MlpWorkspaceImpl;
}  // namespace detail

class Mlp;

// Per-caller activations (two hidden vectors). One per thread / controller. Movable.
class MlpWorkspace {
 public:
  explicit MlpWorkspace(const Mlp& mlp);  // allocates; forward then never does
  ~MlpWorkspace();
  MlpWorkspace(MlpWorkspace&&) noexcept;
  MlpWorkspace& operator=(MlpWorkspace&&) noexcept;
  size_t bytes() const noexcept;

 private:
  friend class Mlp;
  std::unique_ptr<detail::MlpWorkspaceImpl> impl_;
};

class Mlp {
 public:
  // `tensors` must hold every mlp_expected_tensors(config) entry with its shape (Model checks
  // files first; this re-checks and throws Error(Format/Shape) naming the tensor).
  Mlp(const ModelConfig& config, const std::map<std::string, Tensor>& tensors, Kernel kernel = Kernel::Auto);
  ~Mlp();
  Mlp(Mlp&&) noexcept;
  Mlp& operator=(Mlp&&) noexcept;

  const ModelConfig& config() const noexcept;
  Kernel kernel() const noexcept;
  int64_t num_params() const noexcept;  // layer weights and biases (not norm.*)
  size_t weight_bytes() const noexcept;  // the arenas, padding included
  int bf16_matrices() const noexcept;
  int int8_matrices() const noexcept;
  int num_matrices() const noexcept;     // n_layers + 1
  size_t forward_bytes() const noexcept;  // weight bytes one forward() streams through
  int64_t forward_macs() const noexcept;

  const float* obs_mean() const noexcept;
  const float* obs_std() const noexcept;
  const float* act_mean() const noexcept;
  const float* act_std() const noexcept;

  // Normalized history obs [T_o*obs_dim] -> normalized action out [action_dim].
  void forward(const float* obs, float* out, MlpWorkspace& ws) const noexcept;

 private:
  friend class MlpWorkspace;
  std::unique_ptr<detail::MlpImpl> impl_;
};

}  // namespace hdc
