// Model loading and the model check (see hdc/model.h).
#include <cmath>
#include <set>

#include "dit_impl.h"
#include "hdc/model.h"

namespace hdc {
namespace {

const HdcConfig& checked(const HdcConfig& c, const std::map<std::string, Tensor>& tensors, const std::string& source) {
  c.validate();
  check_model_tensors(c, tensors, source);
  return c;
}

HdcConfig config_of(const SafetensorsFile& file, const std::string& source) {
  auto it = file.metadata.find("hdc.config");
  if (it == file.metadata.end()) throw Error(Status::Format, source + ": __metadata__ has no \"hdc.config\"");
  try {
    return parse_hdc_config(it->second);
  } catch (const Error& e) {
    throw Error(e.status(), source + ": " + e.what());
  }
}

}  // namespace

void check_model_tensors(const HdcConfig& config, const std::map<std::string, Tensor>& tensors,
                         const std::string& source) {
  const ModelConfig& m = config.model;
  const std::vector<TensorSpec> specs = expected_tensors(m);
  std::set<std::string> names;
  for (const TensorSpec& s : specs) {
    names.insert(s.name);
    auto it = tensors.find(s.name);
    if (it == tensors.end())
      throw Error(Status::Format, source + ": missing tensor \"" + s.name + "\" (expected " + shape_str(s.shape) +
                                      " = " + s.dims + ")");
    if (it->second.shape != s.shape && m.kind == ModelKind::Mlp)
      throw Error(Status::Shape,
                  source + ": tensor \"" + s.name + "\" has shape " + shape_str(it->second.shape) + " but hdc.config " +
                      "(kind mlp, obs_dim " + std::to_string(m.obs_dim) + ", obs_horizon " +
                      std::to_string(m.obs_horizon) + ", hidden_dim " + std::to_string(m.hidden_dim) +
                      ", action_dim " + std::to_string(m.action_dim) + ") needs " + shape_str(s.shape) + " = " +
                      s.dims);
    if (it->second.shape != s.shape)
      throw Error(Status::Shape,
                  source + ": tensor \"" + s.name + "\" has shape " + shape_str(it->second.shape) + " but hdc.config " +
                      "(d_model " + std::to_string(m.d_model) + ", ffn_dim " + std::to_string(m.ffn_dim) +
                      ", obs_dim " + std::to_string(m.obs_dim) + ", action_dim " + std::to_string(m.action_dim) +
                      ", obs_horizon " + std::to_string(m.obs_horizon) + ", action_horizon " +
                      std::to_string(m.action_horizon) + ") needs " + shape_str(s.shape) + " = " + s.dims);
  }
  // INT8 weight-only (docs/design.md): an I8 linear weight matrix and its float32 row scales.
  for (const TensorSpec& s : specs) {
    const Tensor& w = tensors.at(s.name);
    if (w.stored != DType::I8) continue;
    if (!is_linear_weight(s))
      throw Error(Status::Format, source + ": tensor \"" + s.name + "\" is I8 but only linear weight matrices may be " +
                                      "INT8 (vectors, norms and *_pos_emb stay float)");
    const std::string sn = s.name + ".scale";
    auto it = tensors.find(sn);
    if (it == tensors.end())
      throw Error(Status::Format, source + ": missing tensor \"" + sn + "\" (the I8 matrix \"" + s.name +
                                      "\" needs one F32 scale per row, [" + std::to_string(s.shape[0]) + "])");
    const Tensor& sc = it->second;
    if (sc.stored != DType::F32)
      throw Error(Status::Format, source + ": tensor \"" + sn + "\" is " + dtype_name(sc.stored) + ", must be F32");
    if (sc.shape != std::vector<int64_t>{s.shape[0]})
      throw Error(Status::Shape, source + ": tensor \"" + sn + "\" has shape " + shape_str(sc.shape) + " but \"" +
                                     s.name + "\" has " + std::to_string(s.shape[0]) + " rows (needs [" +
                                     std::to_string(s.shape[0]) + "])");
    for (size_t i = 0; i < sc.data.size(); ++i)
      if (!(std::isfinite(sc.data[i]) && sc.data[i] > 0.0f))
        throw Error(Status::Format, source + ": tensor \"" + sn + "\"[" + std::to_string(i) + "] = " +
                                        std::to_string(sc.data[i]) + " must be finite and > 0");
    names.insert(sn);
  }
  for (const auto& kv : tensors)
    if (!names.count(kv.first) && m.kind == ModelKind::Mlp)
      throw Error(Status::Format, source + ": unexpected tensor \"" + kv.first + "\" (not part of an MLP with " +
                                      std::to_string(m.n_layers) + " hidden layers: layers.0 .. layers." +
                                      std::to_string(m.n_layers) + ")");
  for (const auto& kv : tensors)
    if (!names.count(kv.first))
      throw Error(Status::Format, source + ": unexpected tensor \"" + kv.first + "\" (not part of a model with " +
                                      std::to_string(m.n_enc_layers) + " encoder and " +
                                      std::to_string(m.n_dec_layers) + " decoder layers)");
  for (const TensorSpec& s : specs) {
    const Tensor& t = tensors.at(s.name);
    for (size_t i = 0; i < t.data.size(); ++i)
      if (!std::isfinite(t.data[i]))
        throw Error(Status::NonFinite, source + ": tensor \"" + s.name + "\" has a non-finite value at flat index " +
                                           std::to_string(i));
  }
  for (const char* n : {"norm.obs_std", "norm.act_std"}) {
    const Tensor& t = tensors.at(n);
    for (size_t i = 0; i < t.data.size(); ++i)
      if (!(t.data[i] > 0.0f))
        throw Error(Status::Format, source + ": tensor \"" + n + "\"[" + std::to_string(i) + "] = " +
                                        std::to_string(t.data[i]) + " must be > 0");
  }
}

Model::Model(const HdcConfig& config, const std::map<std::string, Tensor>& tensors, const std::string& source,
             Kernel kernel)
    : config_(checked(config, tensors, source)),
      // An MLP has no schedule: the default one stands in (schedule() is unused for it).
      schedule_(config.model.kind == ModelKind::Mlp ? ScheduleConfig{} : config.schedule) {
  if (config.model.kind == ModelKind::Mlp)
    mlp_ = std::make_unique<Mlp>(config.model, tensors, kernel);
  else
    dit_ = std::make_unique<DiT>(config.model, config.schedule.num_levels, tensors, kernel);
}

std::shared_ptr<const Model> Model::from_file(const SafetensorsFile& file, const std::string& source, Kernel kernel) {
  auto m = std::make_shared<Model>(config_of(file, source), file.tensors, source, kernel);
  m->metadata_ = file.metadata;
  return m;
}

std::shared_ptr<const Model> Model::load(const std::string& path, Kernel kernel) {
  return from_file(read_safetensors(path), path, kernel);
}

size_t Model::memory_bytes() const noexcept {
  // The DiT object itself is one pointer to its layer views (detail::DiTImpl), which count here.
  if (mlp_) {
    size_t bytes = sizeof(Model) + sizeof(Mlp) + mlp_->weight_bytes() + 512 +
                   static_cast<size_t>(config_.model.n_layers + 1) * sizeof(detail::Lin) + config_.json.size();
    for (const auto& kv : metadata_) bytes += kv.first.size() + kv.second.size() + 64;
    return bytes;
  }
  size_t bytes = sizeof(Model) - sizeof(std::unique_ptr<DiT>) + sizeof(DiT) + sizeof(detail::DiTImpl) +
                 dit_->weight_bytes();
  bytes += static_cast<size_t>(config_.schedule.num_levels + 1) * 3 * sizeof(double);  // schedule tables
  bytes += static_cast<size_t>(config_.model.n_enc_layers + config_.model.n_dec_layers) * 256;  // layer views
  bytes += config_.json.size();
  for (const auto& kv : metadata_) bytes += kv.first.size() + kv.second.size() + 64;
  return bytes;
}

}  // namespace hdc
