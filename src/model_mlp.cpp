// The MLP baseline (see hdc/mlp.h): its layers packed into the DiT's arena layout and run by
// the DiT's linear kernels (src/dit_impl.h). Named model_* so that every build of the model
// sources (hdc_core, tests/model.cmake's nomalloc build) has it.
#include "hdc/mlp.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "dit_impl.h"

namespace hdc {
namespace {

size_t pad16(size_t n) { return (n + 15) / 16 * 16; }
size_t pad64(size_t n) { return (n + 63) / 64 * 64; }

detail::Packing packing_of(const Tensor& t) {
  return t.stored == DType::BF16 ? detail::Packing::BF16 : t.stored == DType::I8 ? detail::Packing::I8
                                                                                  : detail::Packing::F32;
}

}  // namespace

std::vector<TensorSpec> mlp_expected_tensors(const ModelConfig& c) {
  std::vector<TensorSpec> s;
  const int64_t h = c.hidden_dim, in = int64_t(c.obs_horizon) * c.obs_dim, a = c.action_dim;
  for (int i = 0; i <= c.n_layers; ++i) {
    const std::string p = "layers." + std::to_string(i);
    const bool first = i == 0, last = i == c.n_layers;
    const int64_t rows = last ? a : h, cols = first ? in : h;
    s.push_back({p + ".weight", {rows, cols},
                 first ? (last ? "[action_dim, obs_horizon*obs_dim]" : "[hidden_dim, obs_horizon*obs_dim]")
                       : (last ? "[action_dim, hidden_dim]" : "[hidden_dim, hidden_dim]")});
    s.push_back({p + ".bias", {rows}, last ? "[action_dim]" : "[hidden_dim]"});
  }
  s.push_back({"norm.obs_mean", {c.obs_dim}, "[obs_dim]"});
  s.push_back({"norm.obs_std", {c.obs_dim}, "[obs_dim]"});
  s.push_back({"norm.act_mean", {a}, "[action_dim]"});
  s.push_back({"norm.act_std", {a}, "[action_dim]"});
  return s;
}

namespace detail {

struct MlpImpl {
  MlpImpl(const ModelConfig& config, const std::map<std::string, Tensor>& tensors, Kernel kernel);
  void forward(const float* obs, float* out, MlpWorkspaceImpl& ws) const noexcept;

  ModelConfig config_;
  Kernel kernel_ = Kernel::Auto;
  LinearFn linear_ = nullptr;
  int64_t num_params_ = 0;
  int bf16_matrices_ = 0, int8_matrices_ = 0;
  int ld_ = 0;  // the padded width of the activation vectors
  AlignedFloats arena_, arena16_, arena8_;
  std::vector<Lin> layers_;
  const float* norm_[4] = {nullptr, nullptr, nullptr, nullptr};
};

struct MlpWorkspaceImpl {
  explicit MlpWorkspaceImpl(const MlpImpl& m) {
    buf_.allocate(2 * static_cast<size_t>(m.ld_));
    a_ = buf_.data();
    b_ = buf_.data() + m.ld_;
  }
  AlignedFloats buf_;
  float *a_ = nullptr, *b_ = nullptr;
};

MlpImpl::MlpImpl(const ModelConfig& config, const std::map<std::string, Tensor>& tensors, Kernel kernel)
    : config_(config), kernel_(kernel) {
  if (config.kind != ModelKind::Mlp) throw Error(Status::InvalidArgument, "Mlp: model.kind is not \"mlp\"");
  config_.validate();
  if (!kernel_supported(kernel))
    throw Error(Status::InvalidArgument, std::string("Mlp: kernel \"") + kernel_name(kernel) +
                                             "\" is not supported on this CPU");
  linear_ = linear_kernel(kernel);
  ld_ = static_cast<int>(pad16(static_cast<size_t>(
      std::max({config.obs_horizon * config.obs_dim, config.hidden_dim, config.action_dim}))));
  const std::vector<TensorSpec> specs = mlp_expected_tensors(config);
  // Pass 1: check every tensor and size the arenas.
  size_t floats = 0, bf16 = 0, i8 = 0;
  for (const TensorSpec& s : specs) {
    auto it = tensors.find(s.name);
    if (it == tensors.end()) throw Error(Status::Format, "missing tensor \"" + s.name + "\"");
    const Tensor& t = it->second;
    if (t.shape != s.shape)
      throw Error(Status::Shape, "tensor \"" + s.name + "\" has shape " + shape_str(t.shape) + ", expected " +
                                     shape_str(s.shape) + " = " + s.dims);
    if (s.shape.size() != 2) {
      if (t.stored == DType::I8)
        throw Error(Status::Format, "tensor \"" + s.name + "\" is I8 but is not a linear weight matrix");
      floats += pad16(t.data.size());
      continue;
    }
    const Packing k = packing_of(t);
    const size_t n = Lin::weight_elements(static_cast<int>(s.shape[0]), static_cast<int>(s.shape[1]), k);
    if (k == Packing::I8) {
      auto sc = tensors.find(s.name + ".scale");
      if (sc == tensors.end())
        throw Error(Status::Format, "missing tensor \"" + s.name + ".scale\" (\"" + s.name + "\" is I8)");
      if (sc->second.shape != std::vector<int64_t>{s.shape[0]})
        throw Error(Status::Shape, "tensor \"" + s.name + ".scale\" has shape " + shape_str(sc->second.shape) +
                                       ", expected [" + std::to_string(s.shape[0]) + "]");
      for (size_t i = 0; i < t.data.size(); ++i)
        if (!(t.data[i] >= -128.0f && t.data[i] <= 127.0f && t.data[i] == std::nearbyint(t.data[i])))
          throw Error(Status::Format, "tensor \"" + s.name + "\" is I8 but holds " + std::to_string(t.data[i]) +
                                          " at flat index " + std::to_string(i));
      floats += pad16(static_cast<size_t>(s.shape[0]));
      i8 += pad64(n);
    } else {
      (k == Packing::BF16 ? bf16 : floats) += n;
    }
  }
  arena_.allocate(floats);
  if (bf16) arena16_.allocate((bf16 + 1) / 2);
  if (i8) arena8_.allocate(i8 / 4);
  // Pass 2: copy / pack. Weight then bias per layer, so a layer's Lin is complete after its bias.
  float* p = arena_.data();
  uint16_t* p16 = reinterpret_cast<uint16_t*>(arena16_.data());
  int8_t* p8 = reinterpret_cast<int8_t*>(arena8_.data());
  for (const TensorSpec& s : specs) {
    const Tensor& t = tensors.at(s.name);
    if (s.name.compare(0, 5, "norm.") != 0) num_params_ += t.numel();
    if (s.shape.size() != 2) {
      std::memcpy(p, t.data.data(), t.data.size() * sizeof(float));
      if (s.name.compare(0, 5, "norm.") == 0) {
        const char* names[4] = {"norm.obs_mean", "norm.obs_std", "norm.act_mean", "norm.act_std"};
        for (int i = 0; i < 4; ++i)
          if (s.name == names[i]) norm_[i] = p;
      } else {
        layers_.back().b = p;
      }
      p += pad16(t.data.size());
      continue;
    }
    const int rows = static_cast<int>(s.shape[0]), cols = static_cast<int>(s.shape[1]);
    const Packing k = packing_of(t);
    Lin l;
    l.out = rows;
    l.in = cols;
    const size_t n = Lin::weight_elements(rows, cols, k);
    if (k == Packing::BF16) {
      pack_bf16(t.data.data(), cols, 0, rows, p16);
      l.wh = p16;
      p16 += n;
      ++bf16_matrices_;
    } else if (k == Packing::I8) {
      const Tensor& sc = tensors.at(s.name + ".scale");
      std::memcpy(p, sc.data.data(), sc.data.size() * sizeof(float));
      l.s = p;
      p += pad16(sc.data.size());
      pack_i8(t.data.data(), cols, 0, rows, p8);
      l.wq = p8;
      p8 += pad64(n);
      ++int8_matrices_;
    } else {
      pack_f32(t.data.data(), cols, 0, rows, p);
      l.w = p;
      p += n;
    }
    layers_.push_back(l);
  }
}

void MlpImpl::forward(const float* obs, float* out, MlpWorkspaceImpl& ws) const noexcept {
  const int in = config_.obs_horizon * config_.obs_dim;
  std::memcpy(ws.a_, obs, sizeof(float) * static_cast<size_t>(in));
  float* x = ws.a_;
  float* y = ws.b_;
  const size_t last = layers_.size() - 1;
  for (size_t i = 0; i < last; ++i) {
    linear_(layers_[i], x, ld_, 1, y, ld_, false);
    for (int j = 0; j < layers_[i].out; ++j) y[j] = y[j] > 0.0f ? y[j] : 0.0f;  // relu
    std::swap(x, y);
  }
  linear_(layers_[last], x, ld_, 1, out, ld_, false);
}

}  // namespace detail

Mlp::Mlp(const ModelConfig& config, const std::map<std::string, Tensor>& tensors, Kernel kernel)
    : impl_(std::make_unique<detail::MlpImpl>(config, tensors, kernel)) {}
Mlp::~Mlp() = default;
Mlp::Mlp(Mlp&&) noexcept = default;
Mlp& Mlp::operator=(Mlp&&) noexcept = default;

const ModelConfig& Mlp::config() const noexcept { return impl_->config_; }
Kernel Mlp::kernel() const noexcept { return impl_->kernel_; }
int64_t Mlp::num_params() const noexcept { return impl_->num_params_; }
size_t Mlp::weight_bytes() const noexcept {
  return (impl_->arena_.size + impl_->arena16_.size + impl_->arena8_.size) * sizeof(float);
}
int Mlp::bf16_matrices() const noexcept { return impl_->bf16_matrices_; }
int Mlp::int8_matrices() const noexcept { return impl_->int8_matrices_; }
int Mlp::num_matrices() const noexcept { return static_cast<int>(impl_->layers_.size()); }
size_t Mlp::forward_bytes() const noexcept {
  size_t b = 0;
  for (const auto& l : impl_->layers_) b += l.bytes();
  return b;
}
int64_t Mlp::forward_macs() const noexcept {
  int64_t n = 0;
  for (const auto& l : impl_->layers_) n += l.macs();
  return n;
}
const float* Mlp::obs_mean() const noexcept { return impl_->norm_[0]; }
const float* Mlp::obs_std() const noexcept { return impl_->norm_[1]; }
const float* Mlp::act_mean() const noexcept { return impl_->norm_[2]; }
const float* Mlp::act_std() const noexcept { return impl_->norm_[3]; }
void Mlp::forward(const float* obs, float* out, MlpWorkspace& ws) const noexcept { impl_->forward(obs, out, *ws.impl_); }

MlpWorkspace::MlpWorkspace(const Mlp& mlp) : impl_(std::make_unique<detail::MlpWorkspaceImpl>(*mlp.impl_)) {}
MlpWorkspace::~MlpWorkspace() = default;
MlpWorkspace::MlpWorkspace(MlpWorkspace&&) noexcept = default;
MlpWorkspace& MlpWorkspace::operator=(MlpWorkspace&&) noexcept = default;
size_t MlpWorkspace::bytes() const noexcept { return impl_->buf_.size * sizeof(float); }

}  // namespace hdc
