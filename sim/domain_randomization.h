// domain_randomization.h — the paper's test-time domain randomization for the MuJoCo H1.
//
// Ranges follow the paper's test table (Table of DR terms, as in OmniH2O/H2H): friction
// scale U(0.6, 1.2) (the paper prints −0.6, which is not physical), base COM offset
// U(−0.1, 0.1) m per axis, link masses ×U(0.7, 1.3), kp and kd ×U(0.75, 1.25) per joint,
// torque noise U(−1, 1)·0.1·effort limit per joint and sim step, control latency
// U(30, 90) ms for evaluation (U(0, 90) ms for data collection), pushes for data only.
// A DrSample is drawn once per episode from a seeded hdc::Rng: same seed, same sample.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "hdc/rng.h"

namespace hdc::sim {

enum class Terrain { Flat, Rough };

// Which world a rollout runs in (the tools' --env): clean = nominal model, no latency, no
// noise; dr = the DR ranges below; dr_noise = dr plus observation noise.
enum class Env { Clean, Dr, DrNoise };

// Parses "clean" | "dr" | "dr_noise"; throws hdc::Error(InvalidArgument) naming the value.
Env parse_env(const std::string& name);
const char* env_name(Env env) noexcept;

struct DrRanges {
  bool enabled = false;                  // false: every sample is nominal
  double friction_lo = 0.6, friction_hi = 1.2;
  double com_offset = 0.1;               // pelvis COM offset, U(−c, c) per axis [m]
  double mass_lo = 0.7, mass_hi = 1.3;   // per robot body (inertia scaled alike)
  double gain_lo = 0.75, gain_hi = 1.25; // kp and kd, independently per joint
  double torque_noise = 0.1;             // fraction of the effort limit, per joint and sim step
  double latency_lo_s = 0.03, latency_hi_s = 0.09;
  double push_interval_s = 0.0;          // 0 = no pushes
  double push_max_vel = 1.0;             // |Δv| per horizontal axis [m/s]
  Terrain terrain = Terrain::Flat;
  double rough_height = 0.03;            // heightfield amplitude for Terrain::Rough [m]

  static DrRanges none() { return DrRanges{}; }
  // The paper's test table (hdc-eval, hdc-track --env dr).
  static DrRanges eval();
  // Data collection: latency U(0, 90) ms and pushes every 5 s of up to 1 m/s.
  static DrRanges data();
  // Throws hdc::Error(InvalidArgument) on an inverted, non-finite or out-of-bounds range (the
  // bounds of with_ranges, and torque noise [0, 1], push interval [0, 3600] s, push velocity
  // [0, 10] m/s, rough height [0, 1] m; the message gives them).
  void validate() const;
  // The tools' --dr-terms: "all" (these ranges), "latency" (only the latency, the model
  // nominal) or "no-latency" (everything but the latency). The draws per episode stay the same,
  // so each episode keeps its other values. Throws hdc::Error(InvalidArgument) naming the value.
  DrRanges with_terms(const std::string& which) const;
  // hdc-collect's --dr-range: "NAME=LO:HI[,NAME=LO:HI...]" narrows or moves ranges, NAME one of
  // friction, mass, gain (kp and kd), latency_ms, com_offset (LO must be 0: the range is
  // U(−HI, HI) per axis) — e.g. to put more data where a model falls (docs/experiments/
  // dr-failures.md). Each term has its allowed range, named in the error: friction [0, 10],
  // mass [1e-6, 100], gain [0, 10], latency_ms [0, 1000], com_offset [0, 0.5] m. Throws
  // hdc::Error(InvalidArgument) naming the bad item.
  DrRanges with_ranges(const std::string& spec) const;
};

struct DrSample {
  double friction_scale = 1.0;
  Eigen::Vector3d com_offset = Eigen::Vector3d::Zero();
  Eigen::VectorXd mass_scale;            // per robot body (the bodies the adapter maps)
  Eigen::VectorXd kp_scale, kd_scale;    // per joint
  double torque_noise = 0.0;             // fraction of the effort limit
  double latency_s = 0.0;
  int latency_steps = 0;                 // latency in sim steps, round(latency_s / dt)
  double push_interval_s = 0.0, push_max_vel = 0.0;

  // The nominal sample (no randomization) for the given sizes.
  static DrSample nominal(int num_bodies, int num_joints);
};

// The sample as JSON (hdc-eval's per_motion "dr", hdc-collect's manifest): friction_scale,
// com_offset [3], mass_scale [bodies], kp_scale / kd_scale [joints], torque_noise, latency_s,
// push_interval_s, each to six decimals: what a failure analysis needs to find the conditions
// a model falls in.
nlohmann::json dr_sample_json(const DrSample& sample);

// Draws one episode's sample. dt is the sim step (for latency_steps).
DrSample sample_dr(const DrRanges& ranges, int num_bodies, int num_joints, double dt, Rng& rng);

}  // namespace hdc::sim
