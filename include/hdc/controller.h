// hdc/controller.h — the streaming controller of one robot (Algorithm 1 of the paper).
//
// Holds the per-robot mutable state around a shared, immutable hdc::Model: the history of the
// last T_o observations (normalized, oldest first), the rolling ActionBuffer, and the DiT
// workspace. reset(obs) fills the history with obs and primes the buffer; step(obs) appends
// obs, encodes the history once, runs the buffer's E denoiser evaluations against that
// memory and returns the clean action, un-normalized.
//
// step() and reset() never allocate, lock, do I/O or throw: they return a Status.
// Faults (docs/reliability.md, "Controller faults"):
//  - a non-finite observation (NaN, ±Inf, or a value whose normalization overflows) gives
//    Status::NonFinite and leaves history and buffer exactly as they were;
//  - step() before the first reset() gives Status::State;
//  - a non-finite network output gives Status::Internal and un-primes the controller (the
//    buffer is poisoned): step() then gives Status::State until the next reset();
//  - finite but out-of-range observations are accepted: each normalized value is clipped to
//    ±obs_clip standard deviations (counted in faults().clipped_obs), and every returned
//    action to act_mean ± action_clip·act_std (faults().clipped_actions), so the output stays
//    finite and bounded whatever the input.
// On every non-Ok status step() still writes a finite safe action: the last action it
// returned, or, before the first successful step after a reset, the model's action mean
// (norm.act_mean, the centre of the training actions). safe_action() is that action.
// One Controller per robot / thread; many Controllers may share one Model.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <vector>

#include "hdc/action_buffer.h"
#include "hdc/model.h"

namespace hdc {

struct ControllerParams {
  uint64_t seed = 0;
  int evals_per_tick = 0;  // 0 = the model's inference.evals_per_tick
  // Overrides the model's inference.sampling when set (action_buffer.h: Sampling).
  std::optional<Sampling> sampling;
  // Out-of-range input bounds in standard deviations of the training data (> 0; design.md
  // normalization): normalized observation values are clipped to ±obs_clip, returned actions
  // to act_mean ± action_clip·act_std. Training data lies within a few std; 10 leaves the
  // model its whole trained range and still bounds a 1e6 rad/s glitch or a goal 100 m away.
  float obs_clip = 10.0f;
  float action_clip = 10.0f;
};

// Running totals of faults seen by one Controller (never reset; read them for logs).
struct ControllerFaults {
  uint64_t nonfinite_obs = 0;      // step/reset calls rejected with Status::NonFinite
  uint64_t not_primed = 0;         // step calls rejected with Status::State
  uint64_t nonfinite_actions = 0;  // steps whose network output was not finite (Status::Internal)
  uint64_t clipped_obs = 0;        // accepted step/reset calls with at least one obs value clipped
  uint64_t clipped_actions = 0;    // steps with at least one action value clipped
};

class Controller {
 public:
  explicit Controller(std::shared_ptr<const Model> model, const ControllerParams& params = {})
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

  const Model& model() const noexcept { return *model_; }
  const ActionBuffer& buffer() const noexcept { return buffer_; }
  int evals_per_tick() const noexcept { return buffer_.evals_per_tick(); }
  int obs_dim() const noexcept { return model_->model_config().obs_dim; }
  int action_dim() const noexcept { return model_->model_config().action_dim; }
  bool primed() const noexcept { return primed_; }
  const float* history() const noexcept { return history_.data(); }  // [T_o][obs_dim], normalized
  const ControllerFaults& faults() const noexcept { return faults_; }
  // What step() writes on a fault: the last returned action, or act_mean after a reset.
  const float* safe_action() const noexcept { return safe_.data(); }
  void write_safe_action(float* action) const noexcept { std::memcpy(action, safe_.data(), sizeof(float) * safe_.size()); }

  // Fills the history with obs (raw, obs_dim values), re-seeds and primes the buffer.
  // Also resets safe_action() to act_mean. A rejected obs leaves everything as it was.
  Status reset(const float* obs) noexcept {
    if (!normalize(obs)) return Status::NonFinite;
    const int od = obs_dim(), to = model_->model_config().obs_horizon;
    for (int t = 0; t < to; ++t) std::memcpy(&history_[static_cast<size_t>(t) * od], frame_.data(), sizeof(float) * od);
    buffer_.reseed(params_.seed);
    buffer_.reset();
    std::memcpy(safe_.data(), model_->dit().act_mean(), sizeof(float) * safe_.size());
    primed_ = true;
    return Status::Ok;
  }

  // One control tick: obs (raw) in, action (raw joint targets, action_dim values) out.
  // On a non-Ok status action holds safe_action() (see the top of this file).
  Status step(const float* obs, float* action) noexcept {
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

  // Heap bytes owned by this controller (workspace, history, buffer), excluding the shared Model.
  size_t memory_bytes() const noexcept {
    const ModelConfig& c = model_->model_config();
    const size_t ta = static_cast<size_t>(c.action_horizon), ad = static_cast<size_t>(c.action_dim);
    return sizeof(*this) + ws_.bytes() + (history_.size() + frame_.size() + action_n_.size() + safe_.size()) * sizeof(float) +
           (2 * ta * ad + ad) * sizeof(float) + ta * sizeof(int) +
           static_cast<size_t>(model_->schedule().num_levels() + 1) * 3 * sizeof(double);
  }

 private:
  static std::shared_ptr<const Model> check(std::shared_ptr<const Model> m) {
    if (!m) throw Error(Status::InvalidArgument, "Controller: model is null");
    return m;
  }
  static const ControllerParams& check(const ControllerParams& p) {
    if (!(p.obs_clip > 0.0f) || !(p.action_clip > 0.0f))
      throw Error(Status::InvalidArgument, "Controller: obs_clip and action_clip must be > 0 (standard deviations)");
    return p;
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
    b.sampling = p.sampling.value_or(m.config().inference.sampling);
    return b;
  }
  // Normalizes obs into the scratch frame_, clipped to ±obs_clip; false (and counted) if any
  // raw or normalized value is not finite. Nothing else is touched, so a rejected frame leaves
  // the controller as it was.
  bool normalize(const float* obs) noexcept {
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

  std::shared_ptr<const Model> model_;
  DiTWorkspace ws_;
  ActionBuffer buffer_;
  ControllerParams params_;
  std::vector<float> history_, frame_, action_n_, safe_;
  ControllerFaults faults_;
  bool primed_ = false;
};

}  // namespace hdc
