// The streaming controller (see hdc/controller.h). Named model_* so that every build of the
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
    : model_(check(std::move(model))),
      ws_(model_->dit()),
      buffer_(model_->schedule(), buffer_config(*model_, params)),
      params_(check(params)) {
  const ModelConfig& c = model_->model_config();
  history_.assign(static_cast<size_t>(c.obs_horizon) * c.obs_dim, 0.0f);
  frame_.assign(static_cast<size_t>(c.obs_dim), 0.0f);
  action_n_.assign(static_cast<size_t>(c.action_dim), 0.0f);
  safe_.assign(model_->dit().act_mean(), model_->dit().act_mean() + c.action_dim);
}

Status Controller::reset(const float* obs) noexcept {
  if (!normalize(obs)) return Status::NonFinite;
  const int od = obs_dim(), to = model_->model_config().obs_horizon;
  for (int t = 0; t < to; ++t) std::memcpy(&history_[static_cast<size_t>(t) * od], frame_.data(), sizeof(float) * od);
  buffer_.reseed(params_.seed);
  buffer_.reset();
  std::memcpy(safe_.data(), model_->dit().act_mean(), sizeof(float) * safe_.size());
  primed_ = true;
  return Status::Ok;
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
  const DiT& dit = model_->dit();
  dit.encode(history_.data(), ws_);  // once per tick, reused by all E evaluations
  buffer_.tick([&](const float* noisy, const int* levels, float* pred) { dit.decode(noisy, levels, pred, ws_); },
               action_n_.data());
  const float* mean = dit.act_mean();
  const float* std = dit.act_std();
  const float k = params_.action_clip;
  bool finite = true, clipped = false;
  for (int j = 0; j < action_dim(); ++j) {
    const float v = action_n_[j];
    finite &= std::isfinite(v);
    clipped |= v > k || v < -k;
    action_n_[j] = std::clamp(v, -k, k);
  }
  if (!finite) {  // only an overflow inside the network can do this: the buffer is poisoned
    ++faults_.nonfinite_actions;
    primed_ = false;
    write_safe_action(action);
    return Status::Internal;
  }
  faults_.clipped_actions += clipped ? 1 : 0;
  for (int j = 0; j < action_dim(); ++j) action[j] = safe_[j] = action_n_[j] * std[j] + mean[j];
  return Status::Ok;
}

size_t Controller::memory_bytes() const noexcept {
  const ModelConfig& c = model_->model_config();
  const size_t ta = static_cast<size_t>(c.action_horizon), ad = static_cast<size_t>(c.action_dim);
  // ws_ itself is one pointer to its slots (detail::DiTWorkspaceImpl), which count here.
  return sizeof(*this) - sizeof(DiTWorkspace) + sizeof(detail::DiTWorkspaceImpl) + ws_.bytes() +
         (history_.size() + frame_.size() + action_n_.size() + safe_.size()) * sizeof(float) +
         (2 * ta * ad + ad) * sizeof(float) + ta * sizeof(int) +
         static_cast<size_t>(model_->schedule().num_levels() + 1) * 3 * sizeof(double);
}

bool Controller::normalize(const float* obs) noexcept {
  const int od = obs_dim();
  const float* mean = model_->dit().obs_mean();
  const float* std = model_->dit().obs_std();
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
