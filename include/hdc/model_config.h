// hdc/model_config.h — the hdc.config metadata of a model file (docs/design.md, "Tensor names").
//
// "model", "schedule" and "inference" are required and their keys are exactly the documented
// ones; "observation", "robot" and "control_hz" are optional for the runtime and kept (with
// the whole JSON text) for the tools that build observations. parse_hdc_config throws
// hdc::Error(Format) naming the offending field.
//
// Baselines (docs/design.md, "Baselines"): model.kind "mlp" (the single-step MLP: no
// "schedule" section — one is an error — and "inference" absent or {}), and for a DiT
// inference.sampler "ddpm" / "ddim" (full-sequence sampling: keys sampler, steps, execute and
// optionally sampling) beside the default "streaming".
#pragma once

#include <string>

#include "hdc/schedule.h"  // ScheduleConfig
#include "hdc/types.h"     // Prediction, Primer, Sampling

namespace hdc {

// The "model" object: the DiT's sizes (see dit.h), or, kind Mlp, the MLP's (mlp.h: obs_dim,
// action_dim, obs_horizon, hidden_dim, n_layers; action_horizon is 1 — one action per call —
// and the DiT fields keep their defaults, unused).
struct ModelConfig {
  ModelKind kind = ModelKind::DiT;  // "kind", optional for a DiT
  int obs_dim = 71;
  int action_dim = 19;
  int obs_horizon = 4;     // T_o
  int action_horizon = 4;  // T_a
  int d_model = 256;
  int n_heads = 8;
  int n_enc_layers = 4;
  int n_dec_layers = 4;
  int ffn_dim = 1024;
  Prediction prediction = Prediction::X0;
  // kind Mlp only:
  int hidden_dim = 0;    // width of every hidden layer
  int n_layers = 0;      // hidden layers (the file has n_layers + 1 linear layers)
  double dropout = 0.0;  // training only, in [0, 1); the runtime ignores it

  // Throws Error(Format) naming the field ("model.d_model ...") when a size is out of range.
  void validate() const;
};

// The "inference" object (a DiT's; an MLP's is empty and this keeps its defaults).
struct InferenceConfig {
  Sampler sampler = Sampler::Streaming;  // optional key "sampler"; absent = streaming
  // sampler Streaming:
  int evals_per_tick = 1;  // E
  Primer primer = Primer::Zero;
  // sampler Ddpm / Ddim:
  int steps = 0;    // denoiser calls per plan: N (ddpm), or S dividing N (ddim)
  int execute = 0;  // actions of each plan executed before re-planning, 1..T_a
  Sampling sampling = Sampling::Stochastic;  // optional key "sampling"; absent = stochastic
};

// The optional observation terms a model was trained with: hdc.config "observation.latency" /
// "observation.prev_action" (booleans, absent = false; observation.h has the layout).
struct ObservationTerms {
  bool latency = false;
  bool prev_action = false;
};

struct HdcConfig {
  ModelConfig model;
  ScheduleConfig schedule;
  InferenceConfig inference;
  // Optional sections (empty / 0 when absent).
  std::string robot;
  double control_hz = 0.0;
  std::string observation_json;  // the "observation" object as JSON text, "" if absent
  std::string observation_goal;  // its "goal" string ("3point" / "full"), "" if absent
  ObservationTerms observation_terms;
  std::string json;              // the full hdc.config text as read (or as written by to_json)

  // Cross-field checks: schedule constructible; streaming: N % T_a == 0, E divides N/T_a;
  // ddpm: steps == N; ddim: steps in 1..N dividing N; both: execute in 1..T_a.
  void validate() const;
  // Denoiser calls of one plan (streaming: E per tick; ddpm / ddim: steps; mlp: 0) and the
  // actions executed per plan (streaming and mlp: 1; ddpm / ddim: execute).
  int calls_per_plan() const noexcept;
  int execute() const noexcept;
};

// Parses and validates the hdc.config JSON text.
HdcConfig parse_hdc_config(const std::string& json_text);

// The required sections (and robot/control_hz/observation when set) as hdc.config JSON.
std::string to_json(const HdcConfig& config);

}  // namespace hdc
