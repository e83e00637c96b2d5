// The DiT forward pass (see hdc/dit.h for the layout and the reasons behind it).
#include "hdc/dit.h"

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

DiT::DiT(const ModelConfig& config, int num_levels, const std::map<std::string, Tensor>& tensors, Kernel kernel,
         size_t max_table_floats)
    : config_(config), num_levels_(num_levels), kernel_(kernel) {
  config.validate();
  if (num_levels < 1) throw Error(Status::InvalidArgument, "DiT: num_levels must be >= 1");
  if (!kernel_supported(kernel))
    throw Error(Status::InvalidArgument, std::string("DiT: kernel \"") + kernel_name(kernel) +
                                             "\" is not supported on this CPU");
  linear_ = detail::linear_kernel(kernel);
  linear_bf16_ = detail::linear_bf16_kernel(kernel);
  const int d = config.d_model;
  ld_d_ = pad16(d);
  ld_f_ = pad16(config.ffn_dim);
  ld_t_ = pad16(4 * d);
  ld_obs_ = pad16(config.obs_dim);
  ld_act_ = pad16(config.action_dim);

  // Pass 1: sizes. Matrices get padded rows; vectors are padded at the end only.
  const std::vector<TensorSpec> specs = expected_tensors(config);
  auto ld_of = [&](const TensorSpec& s) -> size_t {
    return s.shape.size() == 2 ? pad16(static_cast<size_t>(s.shape[1])) : 0;
  };
  auto padded = [&](const TensorSpec& s) -> size_t {
    return s.shape.size() == 2 ? static_cast<size_t>(s.shape[0]) * ld_of(s) : pad16(static_cast<size_t>(s.shape[0]));
  };
  // Linear-layer matrices the file stores as BF16 go to the 16-bit arena (the *_pos_emb
  // tables are added, not multiplied, and stay float32 like every vector).
  auto in_bf16 = [&](const TensorSpec& s) {
    if (s.shape.size() != 2 || s.name.size() < 8 || s.name.compare(s.name.size() - 8, 8, "_pos_emb") == 0) return false;
    auto it = tensors.find(s.name);
    return it != tensors.end() && it->second.stored == DType::BF16;
  };
  size_t total = 0, total16 = 0;
  for (const auto& s : specs) (in_bf16(s) ? total16 : total) += padded(s);
  const size_t table_floats = static_cast<size_t>(num_levels + 1) * ld_d_;
  const bool tabulate = table_floats <= max_table_floats;
  if (tabulate) total += table_floats;
  arena_.allocate(total);
  if (total16) arena16_.allocate((total16 + 1) / 2);

  // Pass 2: copy, checking presence and shape.
  std::map<std::string, const float*> where;
  std::map<std::string, const uint16_t*> where16;
  float* p = arena_.data();
  uint16_t* p16 = reinterpret_cast<uint16_t*>(arena16_.data());
  for (const auto& s : specs) {
    auto it = tensors.find(s.name);
    if (it == tensors.end()) throw Error(Status::Format, "missing tensor \"" + s.name + "\"");
    if (it->second.shape != s.shape)
      throw Error(Status::Shape, "tensor \"" + s.name + "\" has shape " + shape_str(it->second.shape) +
                                     ", expected " + shape_str(s.shape) + " = " + s.dims);
    const float* src = it->second.data.data();
    if (s.name.compare(0, 5, "norm.") != 0) num_params_ += it->second.numel();
    if (s.shape.size() == 2 && s.name.compare(s.name.size() - 8, 8, "_pos_emb") != 0) ++num_matrices_;
    if (in_bf16(s)) {
      // Exact: the float32 values came from bf16, so their low 16 bits are zero.
      const size_t rows = static_cast<size_t>(s.shape[0]), cols = static_cast<size_t>(s.shape[1]), ld = ld_of(s);
      for (size_t r = 0; r < rows; ++r)
        for (size_t c = 0; c < cols; ++c) {
          uint32_t bits;
          std::memcpy(&bits, src + r * cols + c, sizeof bits);
          p16[r * ld + c] = static_cast<uint16_t>(bits >> 16);
        }
      ++bf16_matrices_;
      where16[s.name] = p16;
      p16 += padded(s);
      continue;
    }
    if (s.shape.size() == 2) {
      const size_t rows = static_cast<size_t>(s.shape[0]), cols = static_cast<size_t>(s.shape[1]), ld = ld_of(s);
      for (size_t r = 0; r < rows; ++r) std::memcpy(p + r * ld, src + r * cols, cols * sizeof(float));
    } else {
      std::memcpy(p, src, static_cast<size_t>(s.shape[0]) * sizeof(float));
    }
    where[s.name] = p;
    p += padded(s);
  }
  auto matrix = [&](const std::string& n, Lin& l) {
    auto h = where16.find(n);
    if (h != where16.end())
      l.wh = h->second;
    else
      l.w = where.at(n);
  };
  auto lin = [&](const std::string& n, int out, int in) {
    Lin l;
    matrix(n + ".weight", l);
    l.b = where.at(n + ".bias");
    l.out = out;
    l.in = in;
    l.ld = pad16(in);
    return l;
  };
  auto norm = [&](const std::string& n) { return Norm{where.at(n + ".weight"), where.at(n + ".bias")}; };
  auto attn = [&](const std::string& n) {
    Attn a;
    a.in_proj.b = where.at(n + ".in_proj_bias");
    a.in_proj.out = 3 * d;
    a.in_proj.in = d;
    a.in_proj.ld = ld_d_;
    matrix(n + ".in_proj_weight", a.in_proj);
    a.out_proj = lin(n + ".out_proj", d, d);
    return a;
  };
  auto layer = [&](const std::string& n, bool decoder) {
    Layer l;
    l.self_attn = attn(n + ".self_attn");
    if (decoder) l.cross_attn = attn(n + ".multihead_attn");
    l.linear1 = lin(n + ".linear1", config.ffn_dim, d);
    l.linear2 = lin(n + ".linear2", d, config.ffn_dim);
    l.norm1 = norm(n + ".norm1");
    l.norm2 = norm(n + ".norm2");
    if (decoder) l.norm3 = norm(n + ".norm3");
    return l;
  };
  obs_emb_ = lin("obs_emb", d, config.obs_dim);
  act_emb_ = lin("act_emb", d, config.action_dim);
  time1_ = lin("time_mlp.0", 4 * d, d);
  time2_ = lin("time_mlp.2", d, 4 * d);
  head_ = lin("head", config.action_dim, d);
  obs_pos_ = where.at("obs_pos_emb");
  act_pos_ = where.at("act_pos_emb");
  enc_norm_ = norm("enc_norm");
  ln_f_ = norm("ln_f");
  for (int i = 0; i < config.n_enc_layers; ++i) enc_.push_back(layer("encoder.layers." + std::to_string(i), false));
  for (int i = 0; i < config.n_dec_layers; ++i) dec_.push_back(layer("decoder.layers." + std::to_string(i), true));
  norm_[0] = where.at("norm.obs_mean");
  norm_[1] = where.at("norm.obs_std");
  norm_[2] = where.at("norm.act_mean");
  norm_[3] = where.at("norm.act_std");

  if (tabulate) {
    DiTWorkspace ws(*this);
    for (int k = 0; k <= num_levels; ++k) time_embedding(k, p + static_cast<size_t>(k) * ld_d_, ws);
    time_table_ = p;
  }
}

size_t DiT::encode_bytes() const noexcept {
  const int d = config_.d_model;
  size_t b = obs_emb_.bytes();
  for (const Layer& l : enc_) b += l.self_attn.in_proj.bytes() + l.self_attn.out_proj.bytes() + l.linear1.bytes() + l.linear2.bytes();
  for (const Layer& l : dec_) b += l.cross_attn.in_proj.rows(d, 2 * d).bytes();  // cross-attention K/V of the memory
  return b;
}

size_t DiT::decode_bytes() const noexcept {
  const int d = config_.d_model;
  size_t b = act_emb_.bytes() + head_.bytes();
  for (const Layer& l : dec_)
    b += l.self_attn.in_proj.bytes() + l.self_attn.out_proj.bytes() + l.cross_attn.in_proj.rows(0, d).bytes() +
         l.cross_attn.out_proj.bytes() + l.linear1.bytes() + l.linear2.bytes();
  return b;
}

DiTWorkspace::DiTWorkspace(const DiT& dit) {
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

void DiT::layer_norm(const Norm& n, const float* x, int T, float* y) const noexcept {
  const int d = config_.d_model;
  for (int t = 0; t < T; ++t) {
    const float* xt = x + static_cast<ptrdiff_t>(t) * ld_d_;
    float* yt = y + static_cast<ptrdiff_t>(t) * ld_d_;
    double sum = 0.0;
    for (int i = 0; i < d; ++i) sum += xt[i];
    const double mean = sum / d;
    double var = 0.0;
    for (int i = 0; i < d; ++i) var += (xt[i] - mean) * (xt[i] - mean);
    const float inv = static_cast<float>(1.0 / std::sqrt(var / d + 1e-5));
    const float m = static_cast<float>(mean);
    for (int i = 0; i < d; ++i) yt[i] = (xt[i] - m) * inv * n.g[i] + n.b[i];
  }
}

void DiT::gelu(float* x, int T) const noexcept {
  // Exact GELU 0.5 x (1 + erf(x/√2)); Eigen's vectorized float erf is accurate to a few ulp.
  for (int t = 0; t < T; ++t) {
    Eigen::Map<Eigen::ArrayXf> a(x + static_cast<ptrdiff_t>(t) * ld_f_, config_.ffn_dim);
    a = 0.5f * a * (1.0f + (a * static_cast<float>(M_SQRT1_2)).erf());
  }
}

void DiT::attention(const float* q, int ldq, const float* k, const float* v, int ldkv, int T, int S, bool causal,
                    float* o, DiTWorkspace& ws) const noexcept {
  const int d = config_.d_model, H = config_.n_heads, dh = d / H;
  const float scale = static_cast<float>(1.0 / std::sqrt(static_cast<double>(dh)));
  float* s = ws.scores_;
  for (int i = 0; i < T; ++i) {
    const float* qi = q + static_cast<ptrdiff_t>(i) * ldq;
    float* oi = o + static_cast<ptrdiff_t>(i) * ld_d_;
    const int n = causal ? std::min(i + 1, S) : S;
    for (int h = 0; h < H; ++h) {
      const int off = h * dh;
      const Eigen::Map<const Eigen::VectorXf> qv(qi + off, dh);
      float mx = -INFINITY;
      for (int j = 0; j < n; ++j) {
        const Eigen::Map<const Eigen::VectorXf> kv(k + static_cast<ptrdiff_t>(j) * ldkv + off, dh);
        s[j] = qv.dot(kv) * scale;
        mx = std::max(mx, s[j]);
      }
      float sum = 0.0f;
      for (int j = 0; j < n; ++j) {
        s[j] = std::exp(s[j] - mx);
        sum += s[j];
      }
      Eigen::Map<Eigen::VectorXf> ov(oi + off, dh);
      ov.setZero();
      for (int j = 0; j < n; ++j)
        ov += (s[j] / sum) * Eigen::Map<const Eigen::VectorXf>(v + static_cast<ptrdiff_t>(j) * ldkv + off, dh);
    }
  }
}

void DiT::time_embedding(int level, float* out, DiTWorkspace& ws) const noexcept {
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

void DiT::encode(const float* obs, DiTWorkspace& ws) const noexcept {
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
    const Lin& ip = dec_[i].cross_attn.in_proj;
    const Lin kv = ip.rows(d, 2 * d);
    float* dst = ws.memkv_ + i * static_cast<size_t>(to) * ldkv;
    linear(kv, ws.h_, ld_d_, to, dst, ldkv, false);
    // K occupies columns [0, d), V columns [d, 2d) of each row.
  }
}

void DiT::decode(const float* noisy, const int* levels, float* out, DiTWorkspace& ws) const noexcept {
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
    const Lin q = l.cross_attn.in_proj.rows(0, d);
    linear(q, ws.h_, ld_d_, ta, ws.qkv_, ld_d_, false);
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

}  // namespace hdc
