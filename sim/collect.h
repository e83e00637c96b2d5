// collect.h — oracle rollouts in MuJoCo recorded as an offline dataset (format hdc-dataset-v1).
//
// Per control tick of an episode (one reference motion, one domain-randomization sample):
//   obs  = ObservationBuilder (3point and full) of the state and the reference at t + control_dt
//          — the one C++ definition the controller uses; post-training adds observation noise
//          (hdc::ObservationNoise) to the recorded observations only,
//   label = the oracle's clean action (one joint target per spec joint),
//   executed = label + action noise (pre-training: per-episode σ ~ U(0, action_noise_max),
//          white Gaussian per tick and joint, clipped to the joint limits) — DART-style, so the
//          data covers states off the oracle's own path together with the action that recovers.
//   executor (optional, DAgger-style): a weights file's controller runs in the loop, seeing the
//          observations the way it would be evaluated (with the stage's observation noise), and
//          executed = label + executor_mix · (its action − label) + action noise; the label stays
//          the oracle's action, so the data cover the states that the learned policy itself reaches.
// Episodes end with their motion, or when the robot fails (mean body distance > 0.5 m or pelvis
// below 0.5 m, the metrics' rule): the last fall_trim_s seconds before the failure are dropped
// (the oracle can no longer recover there), the rest is kept unless drop_fallen.
//
// Output directory (the sizes are the H1's: 19 spec joints, 3- and 23-body goal sets):
//   manifest.json  {"format": "hdc-dataset-v1", "stage", "control_hz": 50, "action_dim": 19,
//                   "obs_dims": {"3point": 71, "full": 251}, "shards": [{"name", "frames",
//                   "episodes"}], "collect": {settings, seed, throughput, fall counts}}
//   shard-00000/   obs_3point.npy f4 [N,71], obs_full.npy f4 [N,251], action.npy f4 [N,19],
//                  episode_ends.npy i8 [M] (exclusive end row of each episode in the shard),
//                  episodes.json (motion, frames, fell, DR sample of every episode)
// Shards hold whole episodes and are written to shard-XXXXX.tmp/ then renamed: a finished
// shard is never half-written, so a rerun with the same settings skips the finished ones.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace hdc::sim {

enum class CollectStage { Pretrain, Posttrain };
CollectStage parse_collect_stage(const std::string& name);  // throws hdc::Error(InvalidArgument)
const char* collect_stage_name(CollectStage s) noexcept;

struct CollectOptions {
  CollectStage stage = CollectStage::Pretrain;
  uint64_t seed = 0;
  int jobs = 1;                   // threads; each owns a Sim, an Oracle and two builders
  int episodes_per_shard = 16;
  int repeats = 1;                // episodes per motion (each with its own DR sample)
  int max_episodes = 0;           // 0 = motions × repeats
  double max_seconds = 0;         // cut episodes to this length (0 = whole motion)
  // The frame rate of each motion file, in the order of the files (a motions folder's manifest
  // "fps"); empty = every file at 30 fps.
  std::vector<double> motion_fps;
  double action_noise_max = -1;   // σ upper bound [rad]; < 0 = stage default (pre 0.05, post 0)
  // Correlation time of the action noise [s]: 0 = white noise per tick (which the PD filters
  // away, so the states stay near the oracle's own); > 0 = an Ornstein–Uhlenbeck process per
  // joint with stationary std σ, which pushes the robot off the reference for ~τ at a time
  // and so records the oracle's corrections from such states (DART-style recovery data).
  double action_noise_tau = 0;
  double obs_noise_level = -1;    // < 0 = stage default (pre 0, post 1 = the paper's scales)
  bool domain_randomization = true;  // DrRanges::data(): latency U(0, 90) ms, pushes, ...
  bool pushes = true;
  std::string dr_range;           // DrRanges::with_ranges spec ("" = the data ranges as they are)
  // A weights file whose controller acts in the loop ("" = the oracle alone executes); it sees
  // the stage's observation noise and the episode's true latency, as hdc-eval runs it.
  std::string executor;
  double executor_mix = 1.0;      // share of the executor's action in the executed targets, (0, 1]
  // The sensing oracle labels (oracle.md "Sensing oracle"): it acts on the stage's sensor noise
  // drawn on the readings, and the recorded observations' state terms are exactly the readings it
  // acted on (the goal terms get their own noise as usual). false: the privileged oracle.
  bool sensing_oracle = false;
  // Push strength |Δv| per horizontal axis [m/s]: DrRanges::data() has 1.0, which the oracle
  // does not survive (measured: every episode fell ~0.4 s after the first push); 0.3 it does.
  double push_max_vel = 0.3;
  double fall_trim_s = 1.0;
  bool drop_fallen = false;
  std::string spec_path;          // robot spec json ("" = default_spec_path(): robots/h1/h1.json)
  std::string scene_path;         // MJCF ("" = default_scene_path(): robots/h1/h1.xml)
  // Replace the dataset in the output folder instead of resuming it or refusing other settings:
  // removes only what a collection writes (manifest.json, shard-*); not part of the settings.
  bool overwrite = false;

  double effective_action_noise() const noexcept;
  double effective_obs_noise() const noexcept;
  void validate() const;          // throws hdc::Error(InvalidArgument)
};

struct ShardInfo {
  std::string name;
  long frames = 0, episodes = 0, fallen = 0;
  bool resumed = false;           // found complete on disk
};

struct CollectResult {
  std::vector<ShardInfo> shards;
  long frames = 0, episodes = 0, fallen = 0, dropped = 0;
  double wall_s = 0, frames_per_s = 0;  // frames collected in this run / wall time
  long frames_this_run = 0;
};

// Progress, called from the collecting threads' coordinator about twice a second.
struct CollectProgress {
  long episodes_done = 0, episodes_total = 0, frames = 0;
  double elapsed_s = 0;
};

// Runs the collection over the motion CSV files (in the given order). Throws hdc::Error naming
// the bad file / setting. The output directory must be new, empty or a dataset this function
// wrote: one that holds a dataset with other settings is an error (not overwritten) unless
// options.overwrite, and one with entries a collection does not write (anything but
// manifest.json and shard-NNNNN of its plan), or with shards but no manifest, is an error
// naming them, with or without overwrite.
CollectResult collect_dataset(const std::vector<std::string>& motion_files, const std::string& out_dir,
                              const CollectOptions& options,
                              const std::function<void(const CollectProgress&)>& progress = {});

// ---- .npy (format version 1.0), written and read here without numpy.
// Writes a C-order array; descr is "<f4" or "<i8". Throws hdc::Error(IO).
void write_npy(const std::string& path, const std::string& descr, const std::vector<long>& shape, const void* data,
               std::size_t bytes);
struct NpyHeader {
  std::string descr;
  bool fortran_order = false;
  std::vector<long> shape;
  std::size_t data_offset = 0;    // bytes from the start of the file
};
// Parses the header; throws hdc::Error(IO/Format) naming the file and what is wrong.
NpyHeader read_npy_header(const std::string& path);

}  // namespace hdc::sim
