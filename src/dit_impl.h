// src/dit_impl.h — the DiT's internals behind hdc/dit.h (private: not installed).
//
// Performance layout: all weights live in one 64-byte-aligned float arena, each matrix packed
// in panels (Lin below) that the linear kernel reads once per call as one stream of aligned
// vectors; vectors and tables are stored flat. Weight matrices that the file
// stores as BF16 stay BF16 in memory (a second, 16-bit arena) and are widened to float32 inside
// the kernel: the arithmetic is unchanged (bf16 -> f32 is exact), the bytes streamed per tick
// halve, and that is what bounds a tick of a large model. I8 matrices (INT8 weight-only) stay
// int8 in a third arena, a quarter of the float32 bytes, with their row scales in the float
// arena: the kernel sums x·q in float32 and multiplies each output by its scale at the store. time_mlp(sinus(k)) depends only
// on the level, so it is tabulated for k = 0..N at construction. encode() computes the
// memory and every decoder layer's cross-attention K/V once; decode() (E times per tick)
// reuses them. All activations live in a DiTWorkspaceImpl sized at construction: encode/decode
// never allocate and never throw.
//
// hdc::DiT and hdc::DiTWorkspace (hdc/dit.h) each own one of these through a pointer; their
// member functions forward here (model_dit.cpp). Tests and benchmarks that need the internals
// put src/ on their own include path and use these types directly.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hdc/dit.h"

namespace hdc {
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

// A linear layer y = x Wᵀ + b inside the arenas (w float32 or wh bf16 is set), W packed in
// panels of kPanel outputs: panel p holds outputs [64p, 64p + w) for every input, input-major,
// w padded to a multiple of 16 with zeros, so one call reads the weights as a single stream
// (model_kernels.cpp says why). float32: element (output 64p + c, input i) at
// p·64·in + i·wp + c (wp = the padded width). bf16: inputs 2k and 2k+1 of output c share one
// 32-bit word (low half 2k, high half 2k+1) at word p·32·in2 + k·wp + c, in2 = in rounded up
// to even, so a shift and a mask widen both. int8 (wq, row scales s): the float32 layout in
// bytes, p·64·in + i·wp + c, so 16 outputs of one input are one 16-byte load.
constexpr int kPanel = 64;
enum class Packing { F32, BF16, I8 };
struct Lin {
  const float* w = nullptr;
  const uint16_t* wh = nullptr;
  const int8_t* wq = nullptr;
  const float* s = nullptr;  // wq's scale per output, s[0..out)
  const float* b = nullptr;
  int out = 0, in = 0;
  static size_t weight_elements(int out, int in, Packing k) noexcept;  // packed size
  size_t bytes() const noexcept;  // weights + bias (+ scales) streamed by one call
  int64_t macs() const noexcept { return static_cast<int64_t>(out) * in; }  // per token
};

// y[t][j] = (accumulate ? y[t][j] : 0) + b[j] + Σ_i W[j][i] x[t][i], t < T, j < out; reads
// x[t][0..in) and writes y[t][0..out) only.
using LinearFn = void (*)(const Lin& l, const float* x, int ldx, int T, float* y, int ldy, bool accumulate) noexcept;
LinearFn linear_kernel(Kernel k) noexcept;
// x[i] = gelu(x[i]), i < n (the exact erf GELU).
using GeluFn = void (*)(float* x, int n) noexcept;
GeluFn gelu_kernel(Kernel k) noexcept;
// y[t] = (x[t] - mean) / sqrt(var + 1e-5) * g + b over d values, t < T (rows ld apart; mean
// and variance in double).
using LayerNormFn = void (*)(const float* g, const float* b, int d, const float* x, int ld, int T, float* y) noexcept;
LayerNormFn layer_norm_kernel(Kernel k) noexcept;
// o[i] (row i, ldo apart) = per head h (dh columns from h dh): Σ_j softmax_j(q_i·k_j / √dh) v_j
// over keys j < S (j <= i when causal); q rows ldq apart, k / v rows ldkv apart; scores holds
// at least S floats (pad16).
struct AttentionShape {
  int T, S, H, dh;
  bool causal;
};
using AttentionFn = void (*)(const AttentionShape& a, const float* q, int ldq, const float* k, const float* v, int ldkv,
                             float* o, int ldo, float* scores) noexcept;
AttentionFn attention_kernel(Kernel k) noexcept;

// Rows [first, first + rows) of src ([*][cols], row-major, float32 values — for I8 the
// integers, for BF16 values exactly representable in bf16) into the panel layout above.
void pack_f32(const float* src, int cols, int first, int rows, float* dst);
void pack_bf16(const float* src, int cols, int first, int rows, uint16_t* dst);
void pack_i8(const float* src, int cols, int first, int rows, int8_t* dst);

struct Norm {
  const float* g = nullptr;
  const float* b = nullptr;
};
// Self-attention projects Q, K and V in one call (in_proj); cross-attention splits in_proj
// into Q (rows [0, d), per decode) and K/V (rows [d, 3d), once per encode).
struct Attn {
  Lin in_proj, q_proj, kv_proj, out_proj;
};
struct Layer {
  Attn self_attn, cross_attn;
  Lin linear1, linear2;
  Norm norm1, norm2, norm3;
};

struct DiTImpl;

// Per-caller activations (hdc::DiTWorkspace): one aligned buffer cut into the slots below.
struct DiTWorkspaceImpl {
  explicit DiTWorkspaceImpl(const DiTImpl& dit);
  AlignedFloats buf_;
  float *obs_ = nullptr, *mem_ = nullptr, *x_ = nullptr, *h_ = nullptr, *qkv_ = nullptr, *att_ = nullptr,
        *ffn_ = nullptr, *memkv_ = nullptr, *act_ = nullptr, *tmlp_ = nullptr, *scores_ = nullptr;
};

// The network (hdc::DiT): the weight arenas and the layer views into them.
struct DiTImpl {
  DiTImpl(const ModelConfig& config, int num_levels, const std::map<std::string, Tensor>& tensors, Kernel kernel,
          size_t max_table_floats);

  size_t encode_bytes() const noexcept;
  size_t decode_bytes() const noexcept;
  int64_t encode_macs() const noexcept;
  int64_t decode_macs() const noexcept;
  void encode(const float* obs, DiTWorkspaceImpl& ws) const noexcept;
  void decode(const float* noisy, const int* levels, float* out, DiTWorkspaceImpl& ws) const noexcept;

  void linear(const Lin& l, const float* x, int ldx, int T, float* y, int ldy, bool acc) const noexcept {
    linear_(l, x, ldx, T, y, ldy, acc);
  }
  void layer_norm(const Norm& n, const float* x, int T, float* y) const noexcept;
  void gelu(float* x, int T) const noexcept;
  // o[i] = Σ_j softmax_j(q_i·k_j/√dh + mask) v_j per head; q/k/v rows with the given strides.
  void attention(const float* q, int ldq, const float* k, const float* v, int ldkv, int T, int S, bool causal,
                 float* o, DiTWorkspaceImpl& ws) const noexcept;
  void time_embedding(int level, float* out, DiTWorkspaceImpl& ws) const noexcept;  // time_mlp(sinus(level))

  // The construction steps, in order (model_dit.cpp).
  struct ArenaPlan {
    size_t floats = 0, bf16 = 0, i8 = 0;  // arena sizes: float32 slots, bf16 values, int8 bytes
    bool tabulate = false;        // the level table fits max_table_floats (and is in `floats`)
  };
  void check_arguments(int num_levels, Kernel kernel) const;
  void set_strides() noexcept;
  ArenaPlan plan_arenas(const std::vector<TensorSpec>& specs, const std::map<std::string, Tensor>& tensors,
                        size_t max_table_floats) const;
  struct Placement {  // where each tensor landed in the arenas
    std::map<std::string, const float*> f32;  // every tensor but the weight matrices
    std::map<std::string, Lin> lin;           // packed weights (biases unset), by matrix name[:part]
    float* end = nullptr;  // the first float after the tensors (the level table goes there)
  };
  Placement copy_tensors(const std::vector<TensorSpec>& specs, const std::map<std::string, Tensor>& tensors);
  void bind_layers(const Placement& at);
  void tabulate_levels(float* table);

  ModelConfig config_;
  int num_levels_ = 0;
  Kernel kernel_ = Kernel::Auto;
  LinearFn linear_ = nullptr;
  GeluFn gelu_ = nullptr;
  LayerNormFn layer_norm_ = nullptr;
  AttentionFn attention_ = nullptr;
  int64_t num_params_ = 0;
  int bf16_matrices_ = 0, int8_matrices_ = 0, num_matrices_ = 0;
  int ld_d_ = 0, ld_f_ = 0, ld_t_ = 0, ld_obs_ = 0, ld_act_ = 0;  // padded row strides
  AlignedFloats arena_;
  AlignedFloats arena16_;  // bf16 matrices, two per float slot (raw storage)
  AlignedFloats arena8_;   // int8 matrices, four per float slot (raw storage)
  Lin obs_emb_, act_emb_, time1_, time2_, head_;
  const float *obs_pos_ = nullptr, *act_pos_ = nullptr;
  Norm enc_norm_, ln_f_;
  std::vector<Layer> enc_, dec_;
  const float* norm_[4] = {nullptr, nullptr, nullptr, nullptr};
  const float* time_table_ = nullptr;  // [N+1][ld_d], or nullptr when evaluated per call
};

}  // namespace detail
}  // namespace hdc
