// tool_support.h — shared parts of the MuJoCo tools: the options they share (over hdc::cli::Args), the policy
// factory, motion discovery, the report (table row and JSON fields of design.md).
#pragma once

#include <map>
#include <optional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "hdc/kinematics.h"
#include "metrics.h"
#include "policy.h"
#include "sim.h"

namespace hdc::sim {

// The tools' command lines: hdc::cli::Args (tools/cli/cli.h, CLI11), read by the *_arg helpers.
using cli::Args;
// The declaration (value name, meaning, default) of an option several tools share, so that
// their --help says the same: policy, env, seed, max-seconds, json, fps, obs-noise-level,
// obs-noise-terms, policy-latency-ms, sampling, oracle-reference, dr-terms. Throws
// hdc::Error(Internal) for another name.
cli::Option shared_option(const std::string& name);

// The range of --max-seconds (hdc-track, hdc-eval; hdc-collect also takes 0): a tenth of a
// second (a few control ticks) to one day.
constexpr double kMinMaxSeconds = 0.1, kMaxMaxSeconds = 86400;
// --max-seconds T as a frame count for track_motion (frames 0 .. T / control_dt); 0 (the whole
// motion) when absent. Throws on T outside [kMinMaxSeconds, kMaxMaxSeconds] or a non-number.
int max_frames_arg(const Args& args, double control_dt);
// The same in two steps, for a tool that parses before it knows control_dt: --max-seconds T
// (nullopt when absent; throws as above), then the frame count (0 for nullopt).
std::optional<double> max_seconds_arg(const Args& args);
int max_frames_for(std::optional<double> max_seconds, double control_dt);

// What a policy needs to be built: the robot (FK for observations), the sim settings.
struct PolicyContext {
  std::shared_ptr<const RobotModel> robot;
  std::shared_ptr<const SimModel> sim_model;
  SimOptions options;
};

// "oracle" → the privileged oracle (oracle.h), "reference_pd" → ReferencePdPolicy, a path
// ending in .safetensors → hdc::Controller + ObservationBuilder (controller_policy.h), and so is
// a bare name such as "h1-full": weights/NAME.safetensors as hdc::data_path finds it. The
// reference motion gives the sample shapes. Throws hdc::Error naming the spec or the file, and
// for a policy_sampling set on oracle / reference_pd (they do not sample).
std::unique_ptr<SimPolicy> make_policy(const std::string& spec, const PolicyContext& ctx, const ReferenceMotion& shape_of);

// The motion files of a directory, sorted by name: the files its manifest.json lists when it has
// one (an hdc-motions folder), else its *.csv files. Throws hdc::Error naming the folder and the
// file when it is missing or not a directory, has none, a *.csv entry is not a regular file (a
// FIFO, a directory, a broken link), a *.csv is not listed in the manifest, a listed file is
// missing, or the manifest is not a finished hdc-motions-v1 manifest.
std::vector<std::string> list_motions(const std::string& dir);
// The frame rate of a motion CSV when nothing says otherwise (LAFAN1 H1 files are 30 fps).
constexpr double kDefaultMotionFps = 30.0;
// A motion file and the frame rate to read it at.
struct MotionFile {
  std::string path;
  double fps = kDefaultMotionFps;
};
// list_motions with each file's frame rate: its manifest entry's "fps", else the manifest's
// top-level "fps", else kDefaultMotionFps (also for a folder without a manifest).
std::vector<MotionFile> list_motion_files(const std::string& dir);
// What an hdc-motions manifest (format hdc-motions-v1) lists: its motions' file names (plain
// names ending in .csv, in manifest order), the frame rate of each (as list_motion_files) and
// whether the run that wrote it finished ("complete": false while hdc-motions runs). Throws
// hdc::Error naming the file otherwise, and naming the file and the motion for an "fps" that is
// not a number in [1, 10000].
struct MotionsManifest {
  bool complete = true;
  std::vector<std::string> files;
  std::vector<double> fps;  // one per file
};
MotionsManifest read_motions_manifest(const std::string& path);
// Checks, before any work, that an output file named by `flag` (e.g. "--json") can be written:
// not a directory, its folder exists, and it (or, when new, its folder) is writable. Throws
// hdc::Error(IO) with a one-line reason naming the flag and the path.
void check_output_file(const std::string& path, const std::string& flag);
std::string motion_name(const std::string& path);  // file name without folder and .csv
// Loads (and so validates) every motion, each at its frame rate, before the first rollout;
// throws hdc::Error naming the file for a bad one or one shorter than two control frames.
std::vector<ReferenceMotion> load_motions(const std::vector<MotionFile>& files, const std::shared_ptr<const RobotModel>& robot);
// The paths of `files`, in order (names for reports).
std::vector<std::string> motion_paths(const std::vector<MotionFile>& files);
// --fps F for a tool given one CSV file (hdc-track, hdc-soak --motion): a number in [1, 10000],
// kDefaultMotionFps without the flag. Throws hdc::Error(InvalidArgument) naming the flag.
double motion_fps_arg(const Args& args);

// What every simulation tool builds first: the H1 (default spec and scene), the motions (all
// validated), the simulator for an environment and seed, and the policy.
struct ToolSetup {
  std::shared_ptr<const RobotModel> robot;
  std::vector<ReferenceMotion> motions;
  std::shared_ptr<const SimModel> sim_model;
  SimOptions options;
  std::unique_ptr<Sim> sim;
  std::unique_ptr<SimPolicy> policy;
};
// The sim and policy settings of a tool's command line: --env, --seed and, where the tool takes
// them, --obs-noise-level, --obs-noise-terms, --policy-latency-ms, --dr-terms, --sampling (the
// *_arg functions below). Throws hdc::Error(InvalidArgument) naming the flag.
SimOptions sim_options_from_args(const Args& args);
// Throws hdc::Error naming the bad motion file or policy.
ToolSetup make_tool_setup(const std::string& policy_spec, const std::vector<MotionFile>& motion_files,
                          const SimOptions& options);
// --obs-noise-level L (dr_noise only, 0 ≤ L ≤ 10; the paper's scales times L) or the
// environment's level. Throws hdc::Error(InvalidArgument) naming the flag.
double obs_noise_level_arg(const Args& args, Env env);
// --obs-noise-terms T,… (dr_noise only): keep the paper's scale for the named terms (dof_pos,
// dof_vel, ang_vel, gravity, goal) and zero the others; "all" or no flag: every term. Throws
// hdc::Error(InvalidArgument) naming an unknown term.
ObservationNoiseScales obs_noise_scales_arg(const Args& args, Env env);
// --policy-latency-ms MS (0 ≤ MS ≤ 1000) in seconds: the control latency a model with the
// latency term is told instead of each episode's true one; −1 without the flag.
double policy_latency_arg(const Args& args);
// --sampling stochastic|deterministic: how models' controllers sample; empty without the flag
// (each model's inference.sampling).
std::optional<hdc::Sampling> sampling_arg(const Args& args);

struct EvalReport {
  std::string policy, env;
  uint64_t seed = 0;
  std::vector<MotionResult> motions;
  std::vector<double> tick_seconds;  // all policy ticks of all motions
  double obs_noise_level = 0;        // the level policies' observations were noised at
  double policy_latency_s = -1;      // the latency told to latency-term models; < 0: the true one
  std::string dr_terms = "all";      // --dr-terms
  std::string obs_noise_terms = "all";  // --obs-noise-terms
  std::string sampling = "model";       // --sampling, or "model" (each model's own)
  uint64_t denoiser_calls = 0;          // the policy's network denoiser calls over all ticks
};

// design.md's JSON: policy, env, motions, success_rate, mpjpe_g_mm, mpjpe_mm, acc_mm, vel_mm,
// tick_ms_p50, per_motion[{name, success, frames, mpjpe_g_mm, mpjpe_mm}], plus the same
// metrics over the successful motions ("succ") and a few extras (seed, tick_ms_p99,
// denoiser_calls_per_tick: the mean over all ticks, 0 for an MLP or the oracle).
nlohmann::json report_json(const EvalReport& report);
// The table: a header line and one row (Succ, E_g-mpjpe, E_mpjpe, E_acc, E_vel, tick).
std::string report_table(const EvalReport& report);
// The p-quantile (0..1, nearest rank) of a sample; NaN when empty.
double percentile(std::vector<double> values, double p);
// Writes JSON to a file; throws hdc::Error(IO) naming it.
void write_json(const std::string& path, const nlohmann::json& j);

}  // namespace hdc::sim
