// hdc/dit.h — the HDC Diffusion Transformer (docs/design.md, "DiT denoiser"), float32.
//
//   mem = enc_norm(encoder(obs_emb(obs) + obs_pos_emb))                      [T_o, d]
//   x   = act_emb(noisy) + act_pos_emb + time_mlp(sinus(k_i))               [T_a, d]
//   x   = causal decoder(x, mem);  out = head(ln_f(x))                      [T_a, action_dim]
//
// Pre-norm layers, exact-erf GELU, LayerNorm eps 1e-5, PyTorch MultiheadAttention layout.
// Everything is in normalized space.
//
// Performance layout: all weights live in one 64-byte-aligned float arena, each matrix
// row-major with rows padded to a multiple of 16 floats (zeros), so the linear kernel streams
// every weight exactly once per call with aligned SIMD loads. Weight matrices that the file
// stores as BF16 stay BF16 in memory (a second, 16-bit arena) and are widened to float32 inside
// the kernel: the arithmetic is unchanged (bf16 -> f32 is exact), the bytes streamed per tick
// halve, and that is what bounds a tick of a large model. time_mlp(sinus(k)) depends only
// on the level, so it is tabulated for k = 0..N at construction. encode() computes the
// memory and every decoder layer's cross-attention K/V once; decode() (E times per tick)
// reuses them. All activations live in a DiTWorkspace sized at construction: encode/decode
// never allocate and never throw.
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
// run time, so the library itself needs no -m flags), otherwise the portable Eigen kernel. The
// SIMD kernels sum in a different order than the generic one (agreement ~1e-6, tested).
enum class Kernel { Auto = 0, Generic = 1, Avx2 = 2, Avx512 = 3 };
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

namespace detail {
// Aligned float storage (64 bytes), zero-initialized.
struct AlignedFloats {
  struct Free {
    void operator()(float* p) const noexcept;
  };
  std::unique_ptr<float[], Free> ptr;
  size_t size = 0;
  void allocate(size_t n);
  float* data() noexcept { return ptr.get(); }
  const float* data() const noexcept { return ptr.get(); }
};

// y[t][j] = (accumulate ? y[t][j] : 0) + b[j] + Σ_i w[j][i] x[t][i], t < T, j < out;
// w is [out][ldw], x rows have ldx >= ldw floats with zeros beyond the input width.
using LinearFn = void (*)(const float* w, const float* b, int out, int ldw, const float* x, int ldx, int T,
                          float* y, int ldy, bool accumulate) noexcept;
LinearFn linear_kernel(Kernel k) noexcept;
// The same with w as bfloat16 bit patterns (the upper 16 bits of the float32), 16-byte aligned rows.
using LinearBf16Fn = void (*)(const uint16_t* w, const float* b, int out, int ldw, const float* x, int ldx, int T,
                              float* y, int ldy, bool accumulate) noexcept;
LinearBf16Fn linear_bf16_kernel(Kernel k) noexcept;
}  // namespace detail

class DiT;

// Per-caller activations. One per thread / controller; reusable across calls.
class DiTWorkspace {
 public:
  explicit DiTWorkspace(const DiT& dit);
  size_t bytes() const noexcept { return buf_.size * sizeof(float); }

 private:
  friend class DiT;
  detail::AlignedFloats buf_;
  float *obs_ = nullptr, *mem_ = nullptr, *x_ = nullptr, *h_ = nullptr, *qkv_ = nullptr, *att_ = nullptr,
        *ffn_ = nullptr, *memkv_ = nullptr, *act_ = nullptr, *tmlp_ = nullptr, *scores_ = nullptr;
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

  const ModelConfig& config() const noexcept { return config_; }
  int num_levels() const noexcept { return num_levels_; }
  Kernel kernel() const noexcept { return kernel_; }
  int64_t num_params() const noexcept { return num_params_; }  // network parameters (not norm.*)
  // Both arenas incl. padding + level table.
  size_t weight_bytes() const noexcept { return (arena_.size + arena16_.size) * sizeof(float); }
  // Weight matrices kept as BF16 (those the file stores as BF16), of all weight matrices.
  int bf16_matrices() const noexcept { return bf16_matrices_; }
  int num_matrices() const noexcept { return num_matrices_; }
  // Weight bytes (padded rows and biases) that encode() and one decode() stream through:
  // a tick reads encode_bytes() + E × decode_bytes() — the memory-bandwidth bound.
  size_t encode_bytes() const noexcept;
  size_t decode_bytes() const noexcept;

  // Normalization statistics (norm.obs_mean, ...), unpadded.
  const float* obs_mean() const noexcept { return norm_[0]; }
  const float* obs_std() const noexcept { return norm_[1]; }
  const float* act_mean() const noexcept { return norm_[2]; }
  const float* act_std() const noexcept { return norm_[3]; }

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
  struct Lin {  // a linear layer inside the arenas: w (float32) or wh (bf16) is set
    const float* w = nullptr;
    const float* b = nullptr;
    int out = 0, in = 0, ld = 0;
    const uint16_t* wh = nullptr;
    // Rows [first, first + count) of this layer.
    Lin rows(int first, int count) const noexcept {
      const ptrdiff_t off = static_cast<ptrdiff_t>(first) * ld;
      return Lin{w ? w + off : nullptr, b + first, count, in, ld, wh ? wh + off : nullptr};
    }
    size_t bytes() const noexcept {  // weights + bias streamed by one call
      return static_cast<size_t>(out) * ld * (wh ? sizeof(uint16_t) : sizeof(float)) + static_cast<size_t>(out) * sizeof(float);
    }
  };
  struct Norm {
    const float* g = nullptr;
    const float* b = nullptr;
  };
  struct Attn {
    Lin in_proj, out_proj;
  };
  struct Layer {
    Attn self_attn, cross_attn;
    Lin linear1, linear2;
    Norm norm1, norm2, norm3;
  };

  void linear(const Lin& l, const float* x, int ldx, int T, float* y, int ldy, bool acc) const noexcept {
    if (l.wh)
      linear_bf16_(l.wh, l.b, l.out, l.ld, x, ldx, T, y, ldy, acc);
    else
      linear_(l.w, l.b, l.out, l.ld, x, ldx, T, y, ldy, acc);
  }
  void layer_norm(const Norm& n, const float* x, int T, float* y) const noexcept;
  void gelu(float* x, int T) const noexcept;
  // o[i] = Σ_j softmax_j(q_i·k_j/√dh + mask) v_j per head; q/k/v rows with the given strides.
  void attention(const float* q, int ldq, const float* k, const float* v, int ldkv, int T, int S, bool causal,
                 float* o, DiTWorkspace& ws) const noexcept;
  void time_embedding(int level, float* out, DiTWorkspace& ws) const noexcept;  // time_mlp(sinus(level))

  ModelConfig config_;
  int num_levels_ = 0;
  Kernel kernel_ = Kernel::Auto;
  detail::LinearFn linear_ = nullptr;
  detail::LinearBf16Fn linear_bf16_ = nullptr;
  int64_t num_params_ = 0;
  int bf16_matrices_ = 0, num_matrices_ = 0;
  int ld_d_ = 0, ld_f_ = 0, ld_t_ = 0, ld_obs_ = 0, ld_act_ = 0;  // padded row strides
  detail::AlignedFloats arena_;
  detail::AlignedFloats arena16_;  // bf16 matrices, two per float slot (raw storage)
  Lin obs_emb_, act_emb_, time1_, time2_, head_;
  const float *obs_pos_ = nullptr, *act_pos_ = nullptr;
  Norm enc_norm_, ln_f_;
  std::vector<Layer> enc_, dec_;
  const float* norm_[4] = {nullptr, nullptr, nullptr, nullptr};
  const float* time_table_ = nullptr;  // [N+1][ld_d], or nullptr when evaluated per call
};

}  // namespace hdc
