// hdc/model_config.h — the hdc.config metadata of a model file (docs/design.md, "Tensor names").
//
// "model", "schedule" and "inference" are required and their keys are exactly the documented
// ones; "observation", "robot" and "control_hz" are optional for the runtime and kept (with
// the whole JSON text) for the tools that build observations. parse_hdc_config throws
// hdc::Error(Format) naming the offending field.
#pragma once

#include <string>

#include "hdc/schedule.h"  // ScheduleConfig
#include "hdc/types.h"     // Prediction, Primer, Sampling

namespace hdc {

// The "model" object: the DiT's sizes (see dit.h).
struct ModelConfig {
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

  // Throws Error(Format) naming the field ("model.d_model ...") when a size is out of range.
  void validate() const;
};

// The "inference" object.
struct InferenceConfig {
  int evals_per_tick = 1;  // E
  Primer primer = Primer::Zero;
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

  // Cross-field checks: N % T_a == 0, E divides N/T_a, schedule constructible.
  void validate() const;
};

// Parses and validates the hdc.config JSON text.
HdcConfig parse_hdc_config(const std::string& json_text);

// The required sections (and robot/control_hz/observation when set) as hdc.config JSON.
std::string to_json(const HdcConfig& config);

}  // namespace hdc
