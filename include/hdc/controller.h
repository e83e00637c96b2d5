// hdc/controller.h — the streaming controller of one robot (Algorithm 1 of the paper).
//
// Holds the per-robot mutable state around a shared, immutable hdc::Model: the history of the
// last T_o observations (normalized, oldest first), the rolling ActionBuffer, and the DiT
// workspace. reset(obs) fills the history with obs and primes the buffer; step(obs) appends
// obs, encodes the history once, runs the buffer's E denoiser evaluations against that
// memory and returns the clean action, un-normalized.
//
// step() and reset() never allocate, lock, do I/O or throw: they return a Status.
// Non-finite observations give Status::NonFinite and leave the state exactly as it was;
// step() before the first reset() gives Status::State.
// One Controller per robot / thread; many Controllers may share one Model.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include "hdc/action_buffer.h"
#include "hdc/model.h"

namespace hdc {

struct ControllerParams {
  uint64_t seed = 0;
  int evals_per_tick = 0;  // 0 = the model's inference.evals_per_tick
  // false: σ = 0 and zero-valued primed/appended actions (deterministic streaming tests).
  bool stochastic = true;
};

class Controller {
 public:
  explicit Controller(std::shared_ptr<const Model> model, const ControllerParams& params = {})
      : model_(check(std::move(model))),
        ws_(model_->dit()),
        buffer_(model_->schedule(), buffer_config(*model_, params)),
        params_(params) {
    const ModelConfig& c = model_->model_config();
    history_.assign(static_cast<size_t>(c.obs_horizon) * c.obs_dim, 0.0f);
    frame_.assign(static_cast<size_t>(c.obs_dim), 0.0f);
    action_n_.assign(static_cast<size_t>(c.action_dim), 0.0f);
  }

  const Model& model() const noexcept { return *model_; }
  const ActionBuffer& buffer() const noexcept { return buffer_; }
  int evals_per_tick() const noexcept { return buffer_.evals_per_tick(); }
  int obs_dim() const noexcept { return model_->model_config().obs_dim; }
  int action_dim() const noexcept { return model_->model_config().action_dim; }
  bool primed() const noexcept { return primed_; }
  const float* history() const noexcept { return history_.data(); }  // [T_o][obs_dim], normalized

  // Fills the history with obs (raw, obs_dim values), re-seeds and primes the buffer.
  Status reset(const float* obs) noexcept {
    if (!normalize(obs)) return Status::NonFinite;
    const int od = obs_dim(), to = model_->model_config().obs_horizon;
    for (int t = 0; t < to; ++t) std::memcpy(&history_[static_cast<size_t>(t) * od], frame_.data(), sizeof(float) * od);
    buffer_.reseed(params_.seed);
    buffer_.reset();
    primed_ = true;
    return Status::Ok;
  }

  // One control tick: obs (raw) in, action (raw joint targets, action_dim values) out.
  Status step(const float* obs, float* action) noexcept {
    if (!primed_) return Status::State;
    if (!normalize(obs)) return Status::NonFinite;
    const int od = obs_dim(), to = model_->model_config().obs_horizon;
    std::memmove(history_.data(), history_.data() + od, sizeof(float) * static_cast<size_t>(to - 1) * od);
    std::memcpy(&history_[static_cast<size_t>(to - 1) * od], frame_.data(), sizeof(float) * od);
    const DiT& dit = model_->dit();
    dit.encode(history_.data(), ws_);  // once per tick, reused by all E evaluations
    buffer_.tick([&](const float* noisy, const int* levels, float* pred) { dit.decode(noisy, levels, pred, ws_); },
                 action_n_.data());
    const float* mean = dit.act_mean();
    const float* std = dit.act_std();
    for (int j = 0; j < action_dim(); ++j) action[j] = action_n_[j] * std[j] + mean[j];
    return Status::Ok;
  }

  // Heap bytes owned by this controller (workspace, history, buffer), excluding the shared Model.
  size_t memory_bytes() const noexcept {
    const ModelConfig& c = model_->model_config();
    const size_t ta = static_cast<size_t>(c.action_horizon), ad = static_cast<size_t>(c.action_dim);
    return sizeof(*this) + ws_.bytes() + (history_.size() + frame_.size() + action_n_.size()) * sizeof(float) +
           (2 * ta * ad + ad) * sizeof(float) + ta * sizeof(int) +
           static_cast<size_t>(model_->schedule().num_levels() + 1) * 3 * sizeof(double);
  }

 private:
  static std::shared_ptr<const Model> check(std::shared_ptr<const Model> m) {
    if (!m) throw Error(Status::InvalidArgument, "Controller: model is null");
    return m;
  }
  static ActionBufferConfig buffer_config(const Model& m, const ControllerParams& p) {
    const int e = p.evals_per_tick == 0 ? m.config().inference.evals_per_tick : p.evals_per_tick;
    if (e < 0) throw Error(Status::InvalidArgument, "Controller: evals_per_tick must be >= 0 (0 = the model's)");
    ActionBufferConfig b;
    b.action_dim = m.model_config().action_dim;
    b.action_horizon = m.model_config().action_horizon;
    b.evals_per_tick = e;
    b.prediction = m.model_config().prediction;
    b.primer = m.config().inference.primer;
    b.seed = p.seed;
    b.stochastic = p.stochastic;
    return b;
  }
  // Normalizes obs into the scratch frame_; false if any raw or normalized value is not
  // finite. No other state is touched, so a rejected frame leaves the controller as it was.
  bool normalize(const float* obs) noexcept {
    const int od = obs_dim();
    const float* mean = model_->dit().obs_mean();
    const float* std = model_->dit().obs_std();
    bool finite = true;
    for (int i = 0; i < od; ++i) {
      frame_[i] = (obs[i] - mean[i]) / std[i];
      finite &= std::isfinite(obs[i]) && std::isfinite(frame_[i]);
    }
    return finite;
  }

  std::shared_ptr<const Model> model_;
  DiTWorkspace ws_;
  ActionBuffer buffer_;
  ControllerParams params_;
  std::vector<float> history_, frame_, action_n_;
  bool primed_ = false;
};

}  // namespace hdc
