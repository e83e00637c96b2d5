// hdc/dit.h — the HDC Diffusion Transformer (docs/design.md, "DiT denoiser"), float32.
//
//   mem = enc_norm(encoder(obs_emb(obs) + obs_pos_emb))                      [T_o, d]
//   x   = act_emb(noisy) + act_pos_emb + time_mlp(sinus(k_i))               [T_a, d]
//   x   = causal decoder(x, mem);  out = head(ln_f(x))                      [T_a, action_dim]
//
// Pre-norm layers, exact-erf GELU, LayerNorm eps 1e-5, PyTorch MultiheadAttention layout.
// Everything is in normalized space.
//
// The weights live in padded, 64-byte-aligned arenas (BF16- and I8-stored matrices stay so and
// are widened inside the kernel; an I8 matrix's row scales multiply its outputs at the store), time_mlp(sinus(k)) is tabulated for every level at construction,
// and encode() computes the memory and the cross-attention K/V once for the E decode() calls
// of a tick. All activations live in a DiTWorkspace sized at construction: encode/decode never
// allocate and never throw. The layout itself is private to the library (src/dit_impl.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hdc/model_config.h"
#include "hdc/safetensors.h"

namespace hdc {

// Matrix-product kernel. Auto picks AVX-512F, else AVX2+FMA, when the CPU has it (checked at
// run time, so the library itself needs no -m flags); on AArch64 NEON (part of the baseline);
// otherwise the portable Eigen kernel. The SIMD kernels sum in a different order than the
// generic one (agreement ~1e-6, tested).
enum class Kernel { Auto = 0, Generic = 1, Avx2 = 2, Avx512 = 3, Neon = 4 };
const char* kernel_name(Kernel k) noexcept;
bool kernel_supported(Kernel k) noexcept;
Kernel resolve_kernel(Kernel k) noexcept;  // what Auto means on this CPU; others unchanged

// The tensor names and shapes a config needs, in docs/design.md order (norm.* last).
struct TensorSpec {
  std::string name;
  std::vector<int64_t> shape;
  const char* dims;  // the shape in config terms, for messages: "[d_model, obs_dim]"
};
std::vector<TensorSpec> expected_tensors(const ModelConfig& config);
// A linear layer's weight matrix (2-D, not one of the *_pos_emb tables): the tensors a file may
// store as INT8 weight-only, I8 values q with the float32 tensor NAME.scale [rows] beside them,
// W[r][i] = q[r][i] * scale[r] (docs/design.md, "INT8 weight-only").
bool is_linear_weight(const TensorSpec& spec) noexcept;
// The INT8 weight-only form of float tensors: every linear weight matrix becomes symmetric I8
// (scale[r] = max_i |W[r][i]| / 127, 1 for an all-zero row; q = round(W / scale)) plus its
// NAME.scale; every other tensor is copied. Throws Error(Format) naming a missing tensor.
std::map<std::string, Tensor> quantize_int8(const ModelConfig& config, const std::map<std::string, Tensor>& tensors);

namespace detail {
struct DiTImpl;           // the weights and layer views (src/dit_impl.h)
struct DiTWorkspaceImpl;  // the activation buffers (src/dit_impl.h)
}  // namespace detail

class DiT;

// Per-caller activations. One per thread / controller; reusable across calls. Movable, not copyable.
class DiTWorkspace {
 public:
  explicit DiTWorkspace(const DiT& dit);  // allocates; encode/decode then never do
  ~DiTWorkspace();
  DiTWorkspace(DiTWorkspace&&) noexcept;
  DiTWorkspace& operator=(DiTWorkspace&&) noexcept;
  size_t bytes() const noexcept;  // the activation buffer

 private:
  friend class DiT;
  std::unique_ptr<detail::DiTWorkspaceImpl> impl_;
};

class DiT {
 public:
  // `tensors` must hold every expected_tensors(config) entry with the right shape (Model checks
  // files; this constructor re-checks and throws Error(Format/Shape) naming the tensor).
  // num_levels = N of the schedule: levels passed to decode must lie in [0, N].
  // time_mlp(sinus(k)) is tabulated for k = 0..N unless the table would exceed
  // max_table_floats; then it is evaluated in decode (same result, slower).
  static constexpr size_t kMaxLevelTableFloats = size_t(1) << 24;
  DiT(const ModelConfig& config, int num_levels, const std::map<std::string, Tensor>& tensors,
      Kernel kernel = Kernel::Auto, size_t max_table_floats = kMaxLevelTableFloats);

  ~DiT();
  DiT(DiT&&) noexcept;
  DiT& operator=(DiT&&) noexcept;

  const ModelConfig& config() const noexcept;
  int num_levels() const noexcept;
  Kernel kernel() const noexcept;
  int64_t num_params() const noexcept;  // network parameters (not norm.*)
  // Both arenas incl. padding + level table.
  size_t weight_bytes() const noexcept;
  // Weight matrices kept as BF16 / INT8 (those the file stores so), of all weight matrices.
  int bf16_matrices() const noexcept;
  int int8_matrices() const noexcept;
  int num_matrices() const noexcept;
  // Weight bytes (padded panels and biases) that encode() and one decode() stream through:
  // a tick reads encode_bytes() + E × decode_bytes() — the memory-bandwidth bound.
  size_t encode_bytes() const noexcept;
  size_t decode_bytes() const noexcept;
  // Multiply-adds of the linear layers in encode() and one decode() (attention's few
  // thousand are left out): the compute bound.
  int64_t encode_macs() const noexcept;
  int64_t decode_macs() const noexcept;

  // Normalization statistics (norm.obs_mean, ...), unpadded.
  const float* obs_mean() const noexcept;
  const float* obs_std() const noexcept;
  const float* act_mean() const noexcept;
  const float* act_std() const noexcept;

  // Encoder memory and cross-attention K/V from normalized obs [T_o*obs_dim], into ws.
  void encode(const float* obs, DiTWorkspace& ws) const noexcept;
  // Prediction [T_a*action_dim] from noisy [T_a*action_dim] at levels [T_a] (each in [0, N]),
  // against the memory of the last encode() on ws.
  void decode(const float* noisy, const int* levels, float* out, DiTWorkspace& ws) const noexcept;
  void forward(const float* obs, const float* noisy, const int* levels, float* out, DiTWorkspace& ws) const noexcept {
    encode(obs, ws);
    decode(noisy, levels, out, ws);
  }

 private:
  friend class DiTWorkspace;
  std::unique_ptr<detail::DiTImpl> impl_;
};

}  // namespace hdc
