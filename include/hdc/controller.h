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
//
// Every model kind runs through the same reset/step (docs/design.md, "Baselines"):
//  - DiT, sampler streaming: the rolling ActionBuffer above, E denoiser calls every tick;
//  - DiT, sampler ddpm / ddim: a ChunkSampler (chunk_sampler.h): when no plan is pending
//    (after reset, or `execute` actions of the plan used) step() encodes the history and runs
//    the plan's `steps` denoiser calls; every step returns the plan's next action;
//  - MLP: step() returns denormalize(MLP(history)).
// Faults and clipping are the same for every kind; a non-finite action un-primes the
// controller (reset drops the plan).
#pragma once

#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <vector>

#include "hdc/action_buffer.h"
#include "hdc/chunk_sampler.h"
#include "hdc/model.h"

namespace hdc {

struct ControllerParams {
  uint64_t seed = 0;
  // 0 = the model's inference.evals_per_tick. Streaming models only: non-zero for a ddpm / ddim
  // or MLP model is an Error(InvalidArgument).
  int evals_per_tick = 0;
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
  explicit Controller(std::shared_ptr<const Model> model, const ControllerParams& params = {});

  const Model& model() const noexcept { return *model_; }
  ModelKind kind() const noexcept { return model_->kind(); }
  // The streaming buffer (precondition: a streaming DiT model, has_buffer()).
  bool has_buffer() const noexcept { return buffer_.has_value(); }
  const ActionBuffer& buffer() const noexcept { return *buffer_; }
  // The ddpm / ddim sampler, nullptr for other kinds.
  const ChunkSampler* chunk_sampler() const noexcept { return chunk_ ? &*chunk_ : nullptr; }
  // E of a streaming model; 0 for the other kinds.
  int evals_per_tick() const noexcept { return buffer_ ? buffer_->evals_per_tick() : 0; }
  // Denoiser calls of one plan: E (streaming, a plan per tick), steps (ddpm / ddim), 0 (mlp).
  int calls_per_plan() const noexcept;
  // Totals since construction: denoiser (decode) calls and successful steps; their ratio is
  // the mean denoiser calls per tick (hdc-bench, hdc-eval).
  uint64_t denoiser_calls() const noexcept { return denoiser_calls_; }
  uint64_t ticks() const noexcept { return ticks_; }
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
  Status reset(const float* obs) noexcept;

  // One control tick: obs (raw) in, action (raw joint targets, action_dim values) out.
  // On a non-Ok status action holds safe_action() (see the top of this file).
  Status step(const float* obs, float* action) noexcept;

  // Heap bytes owned by this controller (workspace, history, buffer), excluding the shared Model.
  size_t memory_bytes() const noexcept;

 private:
  // Normalizes obs into the scratch frame_, clipped to ±obs_clip; false (and counted) if any
  // raw or normalized value is not finite. Nothing else is touched, so a rejected frame leaves
  // the controller as it was.
  bool normalize(const float* obs) noexcept;

  // The network's output for this tick into action_n_ (normalized); false on a non-finite value.
  void infer() noexcept;
  std::shared_ptr<const Model> model_;
  ControllerParams params_;
  std::optional<DiTWorkspace> ws_;      // kind DiT
  std::optional<MlpWorkspace> mlp_ws_;  // kind Mlp
  std::optional<ActionBuffer> buffer_;  // streaming
  std::optional<ChunkSampler> chunk_;   // ddpm / ddim
  uint64_t denoiser_calls_ = 0, ticks_ = 0;
  std::vector<float> history_, frame_, action_n_, safe_;
  ControllerFaults faults_;
  bool primed_ = false;
};

}  // namespace hdc
