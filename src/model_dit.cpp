// The DiT: construction and the forward pass (src/dit_impl.h has the layout and the reasons
// behind it), and hdc::DiT / hdc::DiTWorkspace over them.
#include "dit_impl.h"
#include "hdc/mlp.h"

#include <Eigen/Core>
#include <unsupported/Eigen/SpecialFunctions>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace hdc {
namespace {

int pad16(int n) { return (n + 15) / 16 * 16; }
size_t pad16(size_t n) { return (n + 15) / 16 * 16; }

}  // namespace

std::vector<TensorSpec> expected_tensors(const ModelConfig& c) {
  if (c.kind == ModelKind::Mlp) return mlp_expected_tensors(c);
  const int64_t d = c.d_model, f = c.ffn_dim, o = c.obs_dim, a = c.action_dim;
  std::vector<TensorSpec> s;
  s.push_back({"obs_emb.weight", {d, o}, "[d_model, obs_dim]"});
  s.push_back({"obs_emb.bias", {d}, "[d_model]"});
  s.push_back({"obs_pos_emb", {c.obs_horizon, d}, "[obs_horizon, d_model]"});
  auto attn = [&](const std::string& p) {
    s.push_back({p + ".in_proj_weight", {3 * d, d}, "[3*d_model, d_model]"});
    s.push_back({p + ".in_proj_bias", {3 * d}, "[3*d_model]"});
    s.push_back({p + ".out_proj.weight", {d, d}, "[d_model, d_model]"});
    s.push_back({p + ".out_proj.bias", {d}, "[d_model]"});
  };
  auto layer = [&](const std::string& p, bool decoder) {
    attn(p + ".self_attn");
    if (decoder) attn(p + ".multihead_attn");
    s.push_back({p + ".linear1.weight", {f, d}, "[ffn_dim, d_model]"});
    s.push_back({p + ".linear1.bias", {f}, "[ffn_dim]"});
    s.push_back({p + ".linear2.weight", {d, f}, "[d_model, ffn_dim]"});
    s.push_back({p + ".linear2.bias", {d}, "[d_model]"});
    for (int n = 1; n <= (decoder ? 3 : 2); ++n) {
      s.push_back({p + ".norm" + std::to_string(n) + ".weight", {d}, "[d_model]"});
      s.push_back({p + ".norm" + std::to_string(n) + ".bias", {d}, "[d_model]"});
    }
  };
  for (int i = 0; i < c.n_enc_layers; ++i) layer("encoder.layers." + std::to_string(i), false);
  s.push_back({"enc_norm.weight", {d}, "[d_model]"});
  s.push_back({"enc_norm.bias", {d}, "[d_model]"});
  s.push_back({"act_emb.weight", {d, a}, "[d_model, action_dim]"});
  s.push_back({"act_emb.bias", {d}, "[d_model]"});
  s.push_back({"act_pos_emb", {c.action_horizon, d}, "[action_horizon, d_model]"});
  s.push_back({"time_mlp.0.weight", {4 * d, d}, "[4*d_model, d_model]"});
  s.push_back({"time_mlp.0.bias", {4 * d}, "[4*d_model]"});
  s.push_back({"time_mlp.2.weight", {d, 4 * d}, "[d_model, 4*d_model]"});
  s.push_back({"time_mlp.2.bias", {d}, "[d_model]"});
  for (int i = 0; i < c.n_dec_layers; ++i) layer("decoder.layers." + std::to_string(i), true);
  s.push_back({"ln_f.weight", {d}, "[d_model]"});
  s.push_back({"ln_f.bias", {d}, "[d_model]"});
  s.push_back({"head.weight", {a, d}, "[action_dim, d_model]"});
  s.push_back({"head.bias", {a}, "[action_dim]"});
  s.push_back({"norm.obs_mean", {o}, "[obs_dim]"});
  s.push_back({"norm.obs_std", {o}, "[obs_dim]"});
  s.push_back({"norm.act_mean", {a}, "[action_dim]"});
  s.push_back({"norm.act_std", {a}, "[action_dim]"});
  return s;
}

// Not the *_pos_emb tables: those are added, not multiplied, and stay float32 like every vector.
bool is_linear_weight(const TensorSpec& s) noexcept {
  return s.shape.size() == 2 && s.name.size() >= 8 && s.name.compare(s.name.size() - 8, 8, "_pos_emb") != 0;
}

std::map<std::string, Tensor> quantize_int8(const ModelConfig& config, const std::map<std::string, Tensor>& tensors) {
  std::map<std::string, Tensor> out = tensors;
  for (const TensorSpec& spec : expected_tensors(config)) {
    if (!is_linear_weight(spec)) continue;
    auto it = out.find(spec.name);
    if (it == out.end()) throw Error(Status::Format, "quantize_int8: missing tensor \"" + spec.name + "\"");
    Tensor& w = it->second;
    const size_t rows = static_cast<size_t>(spec.shape[0]), cols = static_cast<size_t>(spec.shape[1]);
    if (w.data.size() != rows * cols)
      throw Error(Status::Shape, "quantize_int8: tensor \"" + spec.name + "\" has shape " + shape_str(w.shape) +
                                     ", expected " + shape_str(spec.shape));
    Tensor scale;
    scale.shape = {spec.shape[0]};
    scale.data.resize(rows);
    for (size_t r = 0; r < rows; ++r) {
      float m = 0.0f;
      for (size_t i = 0; i < cols; ++i) m = std::max(m, std::abs(w.data[r * cols + i]));
      const float sc = m > 0.0f ? m / 127.0f : 1.0f;
      scale.data[r] = sc;
      for (size_t i = 0; i < cols; ++i)
        w.data[r * cols + i] = std::clamp(std::nearbyint(w.data[r * cols + i] / sc), -127.0f, 127.0f);
    }
    w.stored = DType::I8;
    out[spec.name + ".scale"] = std::move(scale);
  }
  return out;
}

namespace detail {
namespace {

// Every tensor but a weight matrix is stored flat, padded at the end to 16 floats.
size_t padded_size(const TensorSpec& s) {
  size_t n = 1;
  for (int64_t d : s.shape) n *= static_cast<size_t>(d);
  return pad16(n);
}
// How a weight matrix is kept: as the file stores it (BF16, I8), float32 otherwise.
Packing packing_of(const TensorSpec& s, const std::map<std::string, Tensor>& tensors) {
  if (!is_linear_weight(s)) return Packing::F32;
  auto it = tensors.find(s.name);
  if (it == tensors.end()) return Packing::F32;
  return it->second.stored == DType::BF16 ? Packing::BF16 : it->second.stored == DType::I8 ? Packing::I8 : Packing::F32;
}
// int8 parts start on a cache line (their sizes are multiples of 16 bytes only).
size_t pad64(size_t n) { return (n + 63) / 64 * 64; }

// The layers a weight matrix is packed as: cross-attention's in_proj is used as Q (per decode)
// and as K/V (per encode), so its row ranges are two layers; every other matrix is one.
struct Part {
  std::string name;
  int first, rows;
};
std::vector<Part> parts(const TensorSpec& s) {
  const int rows = static_cast<int>(s.shape[0]);
  const std::string cross = "multihead_attn.in_proj_weight";
  if (s.name.size() > cross.size() && s.name.compare(s.name.size() - cross.size(), cross.size(), cross) == 0)
    return {{s.name + ":q", 0, rows / 3}, {s.name + ":kv", rows / 3, rows - rows / 3}};
  return {{s.name, 0, rows}};
}

}  // namespace

// Rows [first, first + rows) of src ([*][cols], row-major) into panels (dit_impl.h, Lin).
void pack_f32(const float* src, int cols, int first, int rows, float* dst) {
  for (int r = 0; r < rows; ++r) {
    const int p = r / kPanel, c = r % kPanel, wp = pad16(std::min(kPanel, rows - p * kPanel));
    float* d = dst + static_cast<size_t>(p) * kPanel * cols + c;
    const float* s = src + static_cast<size_t>(first + r) * cols;
    for (int i = 0; i < cols; ++i) d[static_cast<size_t>(i) * wp] = s[i];
  }
}
void pack_bf16(const float* src, int cols, int first, int rows, uint16_t* dst) {
  const int in2 = (cols + 1) / 2 * 2;
  for (int r = 0; r < rows; ++r) {
    const int p = r / kPanel, c = r % kPanel, wp = pad16(std::min(kPanel, rows - p * kPanel));
    uint16_t* d = dst + static_cast<size_t>(p) * kPanel * in2 + 2 * c;
    const float* s = src + static_cast<size_t>(first + r) * cols;
    for (int i = 0; i < cols; ++i) {
      // Exact: the float32 values came from bf16, so their low 16 bits are zero.
      uint32_t bits;
      std::memcpy(&bits, s + i, sizeof bits);
      d[static_cast<size_t>(i / 2) * 2 * wp + (i & 1)] = static_cast<uint16_t>(bits >> 16);
    }
  }
}

void pack_i8(const float* src, int cols, int first, int rows, int8_t* dst) {
  for (int r = 0; r < rows; ++r) {
    const int p = r / kPanel, c = r % kPanel, wp = pad16(std::min(kPanel, rows - p * kPanel));
    int8_t* d = dst + static_cast<size_t>(p) * kPanel * cols + c;
    const float* s = src + static_cast<size_t>(first + r) * cols;
    for (int i = 0; i < cols; ++i) d[static_cast<size_t>(i) * wp] = static_cast<int8_t>(s[i]);  // integers (checked)
  }
}

namespace {

// Layer views into the arenas, by tensor name.
Lin bind_lin(const DiTImpl::Placement& at, const std::string& weight, const float* bias) {
  Lin l = at.lin.at(weight);
  l.b = bias;
  return l;
}
Lin bind_lin(const DiTImpl::Placement& at, const std::string& n) {
  return bind_lin(at, n + ".weight", at.f32.at(n + ".bias"));
}
Norm bind_norm(const DiTImpl::Placement& at, const std::string& n) {
  return Norm{at.f32.at(n + ".weight"), at.f32.at(n + ".bias")};
}
Attn bind_attn(const DiTImpl::Placement& at, const std::string& n, bool cross, int d) {
  Attn a;
  const float* b = at.f32.at(n + ".in_proj_bias");
  if (cross) {
    a.q_proj = bind_lin(at, n + ".in_proj_weight:q", b);
    a.kv_proj = bind_lin(at, n + ".in_proj_weight:kv", b + d);
  } else {
    a.in_proj = bind_lin(at, n + ".in_proj_weight", b);
  }
  a.out_proj = bind_lin(at, n + ".out_proj");
  return a;
}
Layer bind_layer(const DiTImpl::Placement& at, const std::string& n, bool decoder, const ModelConfig& c) {
  Layer l;
  l.self_attn = bind_attn(at, n + ".self_attn", false, c.d_model);
  if (decoder) l.cross_attn = bind_attn(at, n + ".multihead_attn", true, c.d_model);
  l.linear1 = bind_lin(at, n + ".linear1");
  l.linear2 = bind_lin(at, n + ".linear2");
  l.norm1 = bind_norm(at, n + ".norm1");
  l.norm2 = bind_norm(at, n + ".norm2");
  if (decoder) l.norm3 = bind_norm(at, n + ".norm3");
  return l;
}

}  // namespace

DiTImpl::DiTImpl(const ModelConfig& config, int num_levels, const std::map<std::string, Tensor>& tensors,
                 Kernel kernel, size_t max_table_floats)
    : config_(config), num_levels_(num_levels), kernel_(kernel) {
  check_arguments(num_levels, kernel);
  linear_ = linear_kernel(kernel);
  gelu_ = gelu_kernel(kernel);
  layer_norm_ = layer_norm_kernel(kernel);
  attention_ = attention_kernel(kernel);
  set_strides();
  const std::vector<TensorSpec> specs = expected_tensors(config);
  const ArenaPlan plan = plan_arenas(specs, tensors, max_table_floats);
  arena_.allocate(plan.floats);
  if (plan.bf16) arena16_.allocate((plan.bf16 + 1) / 2);
  if (plan.i8) arena8_.allocate(plan.i8 / 4);  // a multiple of 64 bytes
  const Placement at = copy_tensors(specs, tensors);
  bind_layers(at);
  if (plan.tabulate) tabulate_levels(at.end);
}

void DiTImpl::check_arguments(int num_levels, Kernel kernel) const {
  config_.validate();
  if (num_levels < 1) throw Error(Status::InvalidArgument, "DiT: num_levels must be >= 1");
  if (!kernel_supported(kernel))
    throw Error(Status::InvalidArgument, std::string("DiT: kernel \"") + kernel_name(kernel) +
                                             "\" is not supported on this CPU");
}

void DiTImpl::set_strides() noexcept {
  const int d = config_.d_model;
  ld_d_ = pad16(d);
  ld_f_ = pad16(config_.ffn_dim);
  ld_t_ = pad16(4 * d);
  ld_obs_ = pad16(config_.obs_dim);
  ld_act_ = pad16(config_.action_dim);
}

// Pass 1: sizes of both arenas, the level table (k = 0..N) after the float32 tensors if it fits.
DiTImpl::ArenaPlan DiTImpl::plan_arenas(const std::vector<TensorSpec>& specs,
                                        const std::map<std::string, Tensor>& tensors, size_t max_table_floats) const {
  ArenaPlan plan;
  for (const auto& s : specs) {
    if (!is_linear_weight(s)) {
      plan.floats += padded_size(s);
      continue;
    }
    const Packing k = packing_of(s, tensors);
    if (k == Packing::I8) plan.floats += pad16(static_cast<size_t>(s.shape[0]));  // the row scales
    for (const Part& p : parts(s)) {
      const size_t n = Lin::weight_elements(p.rows, static_cast<int>(s.shape[1]), k);
      if (k == Packing::I8)
        plan.i8 += pad64(n);
      else
        (k == Packing::BF16 ? plan.bf16 : plan.floats) += n;
    }
  }
  const size_t table_floats = static_cast<size_t>(num_levels_ + 1) * ld_d_;
  plan.tabulate = table_floats <= max_table_floats;
  if (plan.tabulate) plan.floats += table_floats;
  return plan;
}

// Pass 2: copy every tensor into its arena, checking presence and shape, in `specs` order.
DiTImpl::Placement DiTImpl::copy_tensors(const std::vector<TensorSpec>& specs,
                                         const std::map<std::string, Tensor>& tensors) {
  Placement at;
  float* p = arena_.data();
  uint16_t* p16 = reinterpret_cast<uint16_t*>(arena16_.data());
  int8_t* p8 = reinterpret_cast<int8_t*>(arena8_.data());
  for (const auto& s : specs) {
    auto it = tensors.find(s.name);
    if (it == tensors.end()) throw Error(Status::Format, "missing tensor \"" + s.name + "\"");
    if (it->second.shape != s.shape)
      throw Error(Status::Shape, "tensor \"" + s.name + "\" has shape " + shape_str(it->second.shape) +
                                     ", expected " + shape_str(s.shape) + " = " + s.dims);
    const float* src = it->second.data.data();
    if (s.name.compare(0, 5, "norm.") != 0) num_params_ += it->second.numel();
    if (!is_linear_weight(s)) {
      if (it->second.stored == DType::I8)  // its integers would be taken for the values
        throw Error(Status::Format, "tensor \"" + s.name + "\" is I8 but is not a linear weight matrix");
      std::memcpy(p, src, it->second.data.size() * sizeof(float));
      at.f32[s.name] = p;
      p += padded_size(s);
      continue;
    }
    ++num_matrices_;
    const Packing k = packing_of(s, tensors);
    bf16_matrices_ += k == Packing::BF16;
    int8_matrices_ += k == Packing::I8;
    const float* scale = nullptr;
    if (k == Packing::I8) {
      auto sc = tensors.find(s.name + ".scale");
      if (sc == tensors.end()) throw Error(Status::Format, "missing tensor \"" + s.name + ".scale\" (\"" + s.name +
                                                               "\" is I8)");
      if (sc->second.shape != std::vector<int64_t>{s.shape[0]})
        throw Error(Status::Shape, "tensor \"" + s.name + ".scale\" has shape " + shape_str(sc->second.shape) +
                                       ", expected [" + std::to_string(s.shape[0]) + "] (one per row of \"" +
                                       s.name + "\")");
      for (size_t i = 0; i < it->second.data.size(); ++i) {
        const float v = it->second.data[i];
        if (!(v >= -128.0f && v <= 127.0f && v == std::nearbyint(v)))
          throw Error(Status::Format, "tensor \"" + s.name + "\" is I8 but holds " + std::to_string(v) +
                                          " at flat index " + std::to_string(i));
      }
      std::memcpy(p, sc->second.data.data(), sc->second.data.size() * sizeof(float));
      scale = p;
      p += pad16(sc->second.data.size());
    }
    const int cols = static_cast<int>(s.shape[1]);
    for (const Part& part : parts(s)) {
      Lin l;
      l.out = part.rows;
      l.in = cols;
      const size_t n = Lin::weight_elements(part.rows, cols, k);
      if (k == Packing::BF16) {
        pack_bf16(src, cols, part.first, part.rows, p16);
        l.wh = p16;
        p16 += n;
      } else if (k == Packing::I8) {
        pack_i8(src, cols, part.first, part.rows, p8);
        l.wq = p8;
        l.s = scale + part.first;
        p8 += pad64(n);
      } else {
        pack_f32(src, cols, part.first, part.rows, p);
        l.w = p;
        p += n;
      }
      at.lin[part.name] = l;
    }
  }
  at.end = p;
  return at;
}

// The layer views (Lin, Norm, Attn, Layer) into the arenas.
void DiTImpl::bind_layers(const Placement& at) {
  const ModelConfig& c = config_;
  obs_emb_ = bind_lin(at, "obs_emb");
  act_emb_ = bind_lin(at, "act_emb");
  time1_ = bind_lin(at, "time_mlp.0");
  time2_ = bind_lin(at, "time_mlp.2");
  head_ = bind_lin(at, "head");
  obs_pos_ = at.f32.at("obs_pos_emb");
  act_pos_ = at.f32.at("act_pos_emb");
  enc_norm_ = bind_norm(at, "enc_norm");
  ln_f_ = bind_norm(at, "ln_f");
  for (int i = 0; i < c.n_enc_layers; ++i) enc_.push_back(bind_layer(at, "encoder.layers." + std::to_string(i), false, c));
  for (int i = 0; i < c.n_dec_layers; ++i) dec_.push_back(bind_layer(at, "decoder.layers." + std::to_string(i), true, c));
  norm_[0] = at.f32.at("norm.obs_mean");
  norm_[1] = at.f32.at("norm.obs_std");
  norm_[2] = at.f32.at("norm.act_mean");
  norm_[3] = at.f32.at("norm.act_std");
}

// time_mlp(sinus(k)) for k = 0..N into `table` ([N+1][ld_d], inside the float arena).
void DiTImpl::tabulate_levels(float* table) {
  DiTWorkspaceImpl ws(*this);
  for (int k = 0; k <= num_levels_; ++k) time_embedding(k, table + static_cast<size_t>(k) * ld_d_, ws);
  time_table_ = table;
}

namespace {
// The layers encode() and one decode() apply, each with its token count.
template <typename F>
void for_each_encode_layer(const DiTImpl& m, F f) {
  const int to = m.config_.obs_horizon;
  f(m.obs_emb_, to);
  for (const Layer& l : m.enc_)
    for (const Lin* x : {&l.self_attn.in_proj, &l.self_attn.out_proj, &l.linear1, &l.linear2}) f(*x, to);
  for (const Layer& l : m.dec_) f(l.cross_attn.kv_proj, to);  // cross-attention K/V of the memory
}
template <typename F>
void for_each_decode_layer(const DiTImpl& m, F f) {
  const int ta = m.config_.action_horizon;
  f(m.act_emb_, ta);
  for (const Layer& l : m.dec_)
    for (const Lin* x : {&l.self_attn.in_proj, &l.self_attn.out_proj, &l.cross_attn.q_proj, &l.cross_attn.out_proj,
                         &l.linear1, &l.linear2})
      f(*x, ta);
  f(m.head_, ta);
}
}  // namespace

size_t DiTImpl::encode_bytes() const noexcept {
  size_t b = 0;
  for_each_encode_layer(*this, [&](const Lin& l, int) { b += l.bytes(); });
  return b;
}
size_t DiTImpl::decode_bytes() const noexcept {
  size_t b = 0;
  for_each_decode_layer(*this, [&](const Lin& l, int) { b += l.bytes(); });
  return b;
}
int64_t DiTImpl::encode_macs() const noexcept {
  int64_t n = 0;
  for_each_encode_layer(*this, [&](const Lin& l, int T) { n += l.macs() * T; });
  return n;
}
int64_t DiTImpl::decode_macs() const noexcept {
  int64_t n = 0;
  for_each_decode_layer(*this, [&](const Lin& l, int T) { n += l.macs() * T; });
  return n;
}

DiTWorkspaceImpl::DiTWorkspaceImpl(const DiTImpl& dit) {
  const ModelConfig& c = dit.config_;
  const size_t to = static_cast<size_t>(c.obs_horizon), ta = static_cast<size_t>(c.action_horizon);
  const size_t tm = std::max(to, ta), ld_d = static_cast<size_t>(dit.ld_d_);
  const size_t sizes[] = {
      to * dit.ld_obs_,                               // obs_
      to * ld_d,                                      // mem_
      ta * ld_d,                                      // x_
      tm * ld_d,                                      // h_
      tm * 3 * ld_d,                                  // qkv_
      tm * ld_d,                                      // att_
      tm * dit.ld_f_,                                 // ffn_
      static_cast<size_t>(c.n_dec_layers) * to * 2 * ld_d,  // memkv_
      ta * dit.ld_act_,                               // act_
      ld_d + static_cast<size_t>(dit.ld_t_),          // tmlp_: sinus input + hidden
      pad16(tm),                                      // scores_
  };
  size_t total = 0;
  for (size_t s : sizes) total += pad16(s);
  buf_.allocate(total);
  float* p = buf_.data();
  float** slots[] = {&obs_, &mem_, &x_, &h_, &qkv_, &att_, &ffn_, &memkv_, &act_, &tmlp_, &scores_};
  for (size_t i = 0; i < sizeof(sizes) / sizeof(sizes[0]); ++i) {
    *slots[i] = p;
    p += pad16(sizes[i]);
  }
}

void DiTImpl::layer_norm(const Norm& n, const float* x, int T, float* y) const noexcept {
  layer_norm_(n.g, n.b, config_.d_model, x, ld_d_, T, y);
}

void DiTImpl::gelu(float* x, int T) const noexcept {
  for (int t = 0; t < T; ++t) gelu_(x + static_cast<ptrdiff_t>(t) * ld_f_, config_.ffn_dim);
}

void DiTImpl::attention(const float* q, int ldq, const float* k, const float* v, int ldkv, int T, int S, bool causal,
                        float* o, DiTWorkspaceImpl& ws) const noexcept {
  const AttentionShape a{T, S, config_.n_heads, config_.d_model / config_.n_heads, causal};
  attention_(a, q, ldq, k, v, ldkv, o, ld_d_, ws.scores_);
}

void DiTImpl::time_embedding(int level, float* out, DiTWorkspaceImpl& ws) const noexcept {
  // sinus(k) in double, rounded to float (the PyTorch reference does the same).
  const int d = config_.d_model, half = d / 2;
  float* in = ws.tmlp_;
  float* hid = ws.tmlp_ + ld_d_;
  for (int j = 0; j < half; ++j) {
    const double f = std::exp(-std::log(10000.0) * j / (half - 1));
    const double arg = level * f;
    in[j] = static_cast<float>(std::sin(arg));
    in[half + j] = static_cast<float>(std::cos(arg));
  }
  linear(time1_, in, ld_d_, 1, hid, ld_t_, false);
  for (int i = 0; i < 4 * d; ++i) {  // Mish: x tanh(softplus(x))
    const double x = hid[i];
    hid[i] = static_cast<float>(x * std::tanh(std::log1p(std::exp(x))));
  }
  linear(time2_, hid, ld_t_, 1, out, ld_d_, false);
}

void DiTImpl::encode(const float* obs, DiTWorkspaceImpl& ws) const noexcept {
  const int d = config_.d_model, to = config_.obs_horizon, od = config_.obs_dim, ld3 = 3 * ld_d_;
  for (int t = 0; t < to; ++t)
    std::memcpy(ws.obs_ + static_cast<ptrdiff_t>(t) * ld_obs_, obs + static_cast<ptrdiff_t>(t) * od, sizeof(float) * od);
  linear(obs_emb_, ws.obs_, ld_obs_, to, ws.mem_, ld_d_, false);
  for (int t = 0; t < to; ++t)
    for (int i = 0; i < d; ++i) ws.mem_[t * ld_d_ + i] += obs_pos_[t * d + i];
  for (const Layer& l : enc_) {
    layer_norm(l.norm1, ws.mem_, to, ws.h_);
    linear(l.self_attn.in_proj, ws.h_, ld_d_, to, ws.qkv_, ld3, false);
    attention(ws.qkv_, ld3, ws.qkv_ + d, ws.qkv_ + 2 * d, ld3, to, to, false, ws.att_, ws);
    linear(l.self_attn.out_proj, ws.att_, ld_d_, to, ws.mem_, ld_d_, true);
    layer_norm(l.norm2, ws.mem_, to, ws.h_);
    linear(l.linear1, ws.h_, ld_d_, to, ws.ffn_, ld_f_, false);
    gelu(ws.ffn_, to);
    linear(l.linear2, ws.ffn_, ld_f_, to, ws.mem_, ld_d_, true);
  }
  layer_norm(enc_norm_, ws.mem_, to, ws.h_);
  // Cross-attention keys/values of the memory: rows [d, 3d) of each in_proj, once per encode.
  const int ldkv = 2 * ld_d_;
  for (size_t i = 0; i < dec_.size(); ++i) {
    const Lin& kv = dec_[i].cross_attn.kv_proj;
    float* dst = ws.memkv_ + i * static_cast<size_t>(to) * ldkv;
    linear(kv, ws.h_, ld_d_, to, dst, ldkv, false);
    // K occupies columns [0, d), V columns [d, 2d) of each row.
  }
}

void DiTImpl::decode(const float* noisy, const int* levels, float* out, DiTWorkspaceImpl& ws) const noexcept {
  const int d = config_.d_model, ta = config_.action_horizon, to = config_.obs_horizon, ad = config_.action_dim;
  const int ld3 = 3 * ld_d_, ldkv = 2 * ld_d_;
  for (int t = 0; t < ta; ++t)
    std::memcpy(ws.act_ + static_cast<ptrdiff_t>(t) * ld_act_, noisy + static_cast<ptrdiff_t>(t) * ad, sizeof(float) * ad);
  linear(act_emb_, ws.act_, ld_act_, ta, ws.x_, ld_d_, false);
  for (int t = 0; t < ta; ++t) {
    float* xt = ws.x_ + static_cast<ptrdiff_t>(t) * ld_d_;
    const float* temb;
    if (time_table_) {
      temb = time_table_ + static_cast<ptrdiff_t>(levels[t]) * ld_d_;
    } else {
      time_embedding(levels[t], ws.h_, ws);
      temb = ws.h_;
    }
    // Same association as PyTorch: (act_emb + act_pos_emb) + time.
    for (int i = 0; i < d; ++i) xt[i] = (xt[i] + act_pos_[t * d + i]) + temb[i];
  }
  for (size_t li = 0; li < dec_.size(); ++li) {
    const Layer& l = dec_[li];
    layer_norm(l.norm1, ws.x_, ta, ws.h_);
    linear(l.self_attn.in_proj, ws.h_, ld_d_, ta, ws.qkv_, ld3, false);
    attention(ws.qkv_, ld3, ws.qkv_ + d, ws.qkv_ + 2 * d, ld3, ta, ta, true, ws.att_, ws);
    linear(l.self_attn.out_proj, ws.att_, ld_d_, ta, ws.x_, ld_d_, true);
    layer_norm(l.norm2, ws.x_, ta, ws.h_);
    linear(l.cross_attn.q_proj, ws.h_, ld_d_, ta, ws.qkv_, ld_d_, false);
    const float* kv = ws.memkv_ + li * static_cast<size_t>(to) * ldkv;
    attention(ws.qkv_, ld_d_, kv, kv + d, ldkv, ta, to, false, ws.att_, ws);
    linear(l.cross_attn.out_proj, ws.att_, ld_d_, ta, ws.x_, ld_d_, true);
    layer_norm(l.norm3, ws.x_, ta, ws.h_);
    linear(l.linear1, ws.h_, ld_d_, ta, ws.ffn_, ld_f_, false);
    gelu(ws.ffn_, ta);
    linear(l.linear2, ws.ffn_, ld_f_, ta, ws.x_, ld_d_, true);
  }
  layer_norm(ln_f_, ws.x_, ta, ws.h_);
  // head writes [T_a][action_dim] unpadded straight into out.
  linear(head_, ws.h_, ld_d_, ta, out, ad, false);
}

}  // namespace detail

// ---- hdc::DiT and hdc::DiTWorkspace forward to their Impl (one pointer each).

DiT::DiT(const ModelConfig& config, int num_levels, const std::map<std::string, Tensor>& tensors, Kernel kernel,
         size_t max_table_floats)
    : impl_(std::make_unique<detail::DiTImpl>(config, num_levels, tensors, kernel, max_table_floats)) {}
DiT::~DiT() = default;
DiT::DiT(DiT&&) noexcept = default;
DiT& DiT::operator=(DiT&&) noexcept = default;

const ModelConfig& DiT::config() const noexcept { return impl_->config_; }
int DiT::num_levels() const noexcept { return impl_->num_levels_; }
Kernel DiT::kernel() const noexcept { return impl_->kernel_; }
int64_t DiT::num_params() const noexcept { return impl_->num_params_; }
size_t DiT::weight_bytes() const noexcept {
  return (impl_->arena_.size + impl_->arena16_.size + impl_->arena8_.size) * sizeof(float);
}
int DiT::bf16_matrices() const noexcept { return impl_->bf16_matrices_; }
int DiT::int8_matrices() const noexcept { return impl_->int8_matrices_; }
int DiT::num_matrices() const noexcept { return impl_->num_matrices_; }
size_t DiT::encode_bytes() const noexcept { return impl_->encode_bytes(); }
size_t DiT::decode_bytes() const noexcept { return impl_->decode_bytes(); }
int64_t DiT::encode_macs() const noexcept { return impl_->encode_macs(); }
int64_t DiT::decode_macs() const noexcept { return impl_->decode_macs(); }
const float* DiT::obs_mean() const noexcept { return impl_->norm_[0]; }
const float* DiT::obs_std() const noexcept { return impl_->norm_[1]; }
const float* DiT::act_mean() const noexcept { return impl_->norm_[2]; }
const float* DiT::act_std() const noexcept { return impl_->norm_[3]; }

void DiT::encode(const float* obs, DiTWorkspace& ws) const noexcept { impl_->encode(obs, *ws.impl_); }
void DiT::decode(const float* noisy, const int* levels, float* out, DiTWorkspace& ws) const noexcept {
  impl_->decode(noisy, levels, out, *ws.impl_);
}

DiTWorkspace::DiTWorkspace(const DiT& dit) : impl_(std::make_unique<detail::DiTWorkspaceImpl>(*dit.impl_)) {}
DiTWorkspace::~DiTWorkspace() = default;
DiTWorkspace::DiTWorkspace(DiTWorkspace&&) noexcept = default;
DiTWorkspace& DiTWorkspace::operator=(DiTWorkspace&&) noexcept = default;
size_t DiTWorkspace::bytes() const noexcept { return impl_->buf_.size * sizeof(float); }

}  // namespace hdc
