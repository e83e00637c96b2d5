// The controller of every model kind (see hdc/controller.h). Named model_* so that every build of the
// model sources (hdc_core, tests/model.cmake's nomalloc build) has it.
#include "hdc/controller.h"

#include "dit_impl.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace hdc {
namespace {

std::shared_ptr<const Model> check(std::shared_ptr<const Model> m) {
  if (!m) throw Error(Status::InvalidArgument, "Controller: model is null");
  return m;
}
const ControllerParams& check(const ControllerParams& p) {
  if (!(p.obs_clip > 0.0f) || !(p.action_clip > 0.0f))
    throw Error(Status::InvalidArgument, "Controller: obs_clip and action_clip must be > 0 (standard deviations)");
  return p;
}
ChunkSamplerConfig chunk_config(const Model& m, const ControllerParams& p) {
  ChunkSamplerConfig c;
  c.action_dim = m.model_config().action_dim;
  c.action_horizon = m.model_config().action_horizon;
  c.sampler = m.config().inference.sampler;
  c.steps = m.config().inference.steps;
  c.execute = m.config().inference.execute;
  c.prediction = m.model_config().prediction;
  c.seed = p.seed;
  c.sampling = p.sampling.value_or(m.config().inference.sampling);
  return c;
}
ActionBufferConfig buffer_config(const Model& m, const ControllerParams& p) {
  const int e = p.evals_per_tick == 0 ? m.config().inference.evals_per_tick : p.evals_per_tick;
  if (e < 0) throw Error(Status::InvalidArgument, "Controller: evals_per_tick must be >= 0 (0 = the model's)");
  ActionBufferConfig b;
  b.action_dim = m.model_config().action_dim;
  b.action_horizon = m.model_config().action_horizon;
  b.evals_per_tick = e;
  b.prediction = m.model_config().prediction;
  b.primer = m.config().inference.primer;
  b.seed = p.seed;
  b.sampling = p.sampling.value_or(m.config().inference.sampling);
  return b;
}

}  // namespace

Controller::Controller(std::shared_ptr<const Model> model, const ControllerParams& params)
    : model_(check(std::move(model))), params_(check(params)) {
  const Model& m = *model_;
  const bool streaming = m.kind() == ModelKind::DiT && m.sampler() == Sampler::Streaming;
  if (!streaming && params.evals_per_tick != 0)
    throw Error(Status::InvalidArgument,
                std::string("Controller: evals_per_tick is for streaming models only (this one is ") +
                    (m.kind() == ModelKind::Mlp ? "an MLP" : std::string("sampler ") + sampler_name(m.sampler())) +
                    "); leave it 0");
  if (m.kind() == ModelKind::Mlp) {
    mlp_ws_.emplace(m.mlp());
  } else {
    ws_.emplace(m.dit());
    if (streaming)
      buffer_.emplace(m.schedule(), buffer_config(m, params));
    else
      chunk_.emplace(m.schedule(), chunk_config(m, params));
  }
  const ModelConfig& c = m.model_config();
  history_.assign(static_cast<size_t>(c.obs_horizon) * c.obs_dim, 0.0f);
  frame_.assign(static_cast<size_t>(c.obs_dim), 0.0f);
  action_n_.assign(static_cast<size_t>(c.action_dim), 0.0f);
  safe_.assign(m.act_mean(), m.act_mean() + c.action_dim);
}

int Controller::calls_per_plan() const noexcept {
  if (buffer_) return buffer_->evals_per_tick();
  if (chunk_) return chunk_->calls_per_plan();
  return 0;
}

Status Controller::reset(const float* obs) noexcept {
  if (!normalize(obs)) return Status::NonFinite;
  const int od = obs_dim(), to = model_->model_config().obs_horizon;
  for (int t = 0; t < to; ++t) std::memcpy(&history_[static_cast<size_t>(t) * od], frame_.data(), sizeof(float) * od);
  if (buffer_) {
    buffer_->reseed(params_.seed);
    buffer_->reset();
  } else if (chunk_) {
    chunk_->reseed(params_.seed);
    chunk_->reset();
  }
  std::memcpy(safe_.data(), model_->act_mean(), sizeof(float) * safe_.size());
  primed_ = true;
  return Status::Ok;
}

void Controller::infer() noexcept {
  if (mlp_ws_) {
    model_->mlp().forward(history_.data(), action_n_.data(), *mlp_ws_);
    return;
  }
  const DiT& dit = model_->dit();
  DiTWorkspace& ws = *ws_;
  if (buffer_) {
    dit.encode(history_.data(), ws);  // once per tick, reused by all E evaluations
    buffer_->tick([&](const float* noisy, const int* levels, float* pred) { dit.decode(noisy, levels, pred, ws); },
                  action_n_.data());
    denoiser_calls_ += static_cast<uint64_t>(buffer_->evals_per_tick());
    return;
  }
  if (chunk_->needs_plan()) {
    dit.encode(history_.data(), ws);  // the planning tick's history, once per plan
    chunk_->plan([&](const float* noisy, const int* levels, float* pred) { dit.decode(noisy, levels, pred, ws); });
    denoiser_calls_ += static_cast<uint64_t>(chunk_->calls_per_plan());
  }
  chunk_->next(action_n_.data());
}

Status Controller::step(const float* obs, float* action) noexcept {
  if (!primed_) {
    ++faults_.not_primed;
    write_safe_action(action);
    return Status::State;
  }
  if (!normalize(obs)) {
    write_safe_action(action);
    return Status::NonFinite;
  }
  const int od = obs_dim(), to = model_->model_config().obs_horizon;
  std::memmove(history_.data(), history_.data() + od, sizeof(float) * static_cast<size_t>(to - 1) * od);
  std::memcpy(&history_[static_cast<size_t>(to - 1) * od], frame_.data(), sizeof(float) * od);
  infer();
  const float* mean = model_->act_mean();
  const float* std = model_->act_std();
  const float k = params_.action_clip;
  bool finite = true, clipped = false;
  for (int j = 0; j < action_dim(); ++j) {
    const float v = action_n_[j];
    finite &= std::isfinite(v);
    clipped |= v > k || v < -k;
    action_n_[j] = std::clamp(v, -k, k);
  }
  if (!finite) {  // only an overflow inside the network can do this: the buffer / plan is poisoned
    ++faults_.nonfinite_actions;
    primed_ = false;
    if (chunk_) chunk_->reset();
    write_safe_action(action);
    return Status::Internal;
  }
  faults_.clipped_actions += clipped ? 1 : 0;
  ++ticks_;
  for (int j = 0; j < action_dim(); ++j) action[j] = safe_[j] = action_n_[j] * std[j] + mean[j];
  return Status::Ok;
}

size_t Controller::memory_bytes() const noexcept {
  const ModelConfig& c = model_->model_config();
  const size_t ta = static_cast<size_t>(c.action_horizon), ad = static_cast<size_t>(c.action_dim);
  const size_t own = (history_.size() + frame_.size() + action_n_.size() + safe_.size()) * sizeof(float);
  if (mlp_ws_) return sizeof(*this) + sizeof(MlpWorkspace) + 64 + mlp_ws_->bytes() + own;
  // ws_ itself is one pointer to its slots (detail::DiTWorkspaceImpl), which count here.
  const size_t sched = static_cast<size_t>(model_->schedule().num_levels() + 1) * 3 * sizeof(double);
  const size_t state = buffer_ ? (2 * ta * ad + ad) * sizeof(float) : 3 * ta * ad * sizeof(float);
  return sizeof(*this) - sizeof(DiTWorkspace) + sizeof(detail::DiTWorkspaceImpl) + ws_->bytes() + own + state +
         ta * sizeof(int) + sched;
}

bool Controller::normalize(const float* obs) noexcept {
  const int od = obs_dim();
  const float* mean = model_->obs_mean();
  const float* std = model_->obs_std();
  const float k = params_.obs_clip;
  bool finite = true, clipped = false;
  for (int i = 0; i < od; ++i) {
    const float v = (obs[i] - mean[i]) / std[i];
    finite &= std::isfinite(obs[i]) && std::isfinite(v);
    clipped |= v > k || v < -k;
    frame_[i] = std::clamp(v, -k, k);
  }
  if (!finite) {
    ++faults_.nonfinite_obs;
    return false;
  }
  faults_.clipped_obs += clipped ? 1 : 0;
  return true;
}

}  // namespace hdc
