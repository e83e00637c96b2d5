// hdc-eval — a folder of reference motions tracked by a policy in MuJoCo: one table row
// (Succ, E_g-mpjpe, E_mpjpe, E_acc, E_vel, policy tick latency) and optionally JSON.
//
//   hdc-eval --policy FILE.safetensors|oracle|reference_pd --motions DIR
//            [--env clean|dr|dr_noise] [--obs-noise-level L] [--obs-noise-terms T,…] [--policy-latency-ms MS]
//            [--oracle-reference conditioned|raw]
//            [--dr-terms all|latency|no-latency] [--sampling stochastic|deterministic]
//            [--seed S] [--max-seconds T] [--json F]
// Motion i of the (name-sorted) folder runs as episode i of the seed: its own DR sample.
// --max-seconds T scores only the first T seconds of every motion (a shorter protocol).
// --obs-noise-level L (dr_noise only) scales the paper's observation noise (1 = dr_noise as specified).
// --obs-noise-terms T,… (dr_noise only) noises only the named terms (dof_pos, dof_vel, ang_vel,
// gravity, goal), to find the sensor whose noise matters.
// --policy-latency-ms MS tells a model with the latency term MS instead of each episode's true
// control latency (a robot's latency is measured once, not known per episode).
// --dr-terms latency|no-latency keeps only the latency / every DR term but the latency (the
// same per-episode draws), to tell their effects apart.
// --sampling overrides how models' controllers sample (default: each model's inference.sampling).
// --oracle-reference raw makes --policy oracle follow the raw reference exactly, without its
// reference conditioner (reference_conditioner.h), to measure what the conditioner does.
// A folder with a manifest.json (hdc-motions') is evaluated by it: a *.csv it does not list is an
// error, as is a *.csv that is not a regular file. Each motion is read at its manifest "fps"
// (per motion, else the top-level one; 30 without a manifest). --json F is checked for writability first.
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hdc/error.h"
#include "tool_support.h"
#include "track.h"

using namespace hdc::sim;

static const char* kUsage =
    "usage: hdc-eval --policy FILE.safetensors|oracle|reference_pd --motions DIR "
    "[--env clean|dr|dr_noise] [--obs-noise-level L] [--obs-noise-terms T,...] [--policy-latency-ms MS] [--oracle-reference conditioned|raw] "
    "[--dr-terms all|latency|no-latency] [--sampling stochastic|deterministic] "
    "[--seed S] [--max-seconds T] [--json F]";

namespace {
void progress(size_t done, size_t total, const std::string& what, int failures) {
  const int width = 30;
  const int fill = static_cast<int>(width * done / total);
  std::fprintf(stderr, "\r[%.*s%*s] %zu/%zu  failed %d  %-32.32s", fill, "##############################",
               width - fill, "", done, total, failures, what.c_str());
  if (done == total) std::fputc('\n', stderr);
  std::fflush(stderr);
}

// What the command line asks for.
struct EvalRun {
  std::string policy_spec;
  Env env = Env::Clean;
  uint64_t seed = 0;
  std::vector<MotionFile> files;  // each read at its manifest's fps
  SimOptions sim_options;
  std::optional<double> max_seconds;
  std::string dr_terms, obs_noise_terms, sampling;
  std::optional<std::string> json_path;
};

// Parses in the order the checks ran before setup; --max-seconds is checked last.
EvalRun parse_run(const Args& args) {
  EvalRun r;
  r.policy_spec = args.get("policy");
  r.env = parse_env(args.get_or("env", "clean"));
  r.seed = args.get_u64("seed", 0);
  r.files = list_motion_files(args.get("motions"));
  r.sim_options = sim_options_from_args(args);
  r.max_seconds = max_seconds_arg(args);
  r.dr_terms = args.get_or("dr-terms", "all");
  r.obs_noise_terms = args.get_or("obs-noise-terms", "all");
  r.sampling = args.get_or("sampling", "model");
  if (args.has("json")) r.json_path = args.get("json");
  if (r.json_path) check_output_file(*r.json_path, "--json");  // before any simulation, not after it
  return r;
}

// Every motion tracked (motion i as episode i of the seed), the table printed, the JSON written.
void run(const EvalRun& r) {
  ToolSetup setup = make_tool_setup(r.policy_spec, r.files, r.sim_options);
  const std::vector<hdc::ReferenceMotion>& motions = setup.motions;
  Sim& sim = *setup.sim;
  const auto& policy = setup.policy;
  const int max_frames = max_frames_for(r.max_seconds, sim.control_dt());

  EvalReport report{policy->name(), env_name(r.env), r.seed, {}, {}, setup.options.obs_noise_level,
                    setup.options.policy_latency_s, r.dr_terms, r.obs_noise_terms, r.sampling};
  int failures = 0;
  for (size_t i = 0; i < motions.size(); ++i) {
    progress(i, motions.size(), motion_name(r.files[i].path), failures);
    TrackResult t = track_motion(sim, *policy, motions[i], motion_name(r.files[i].path), i, {}, max_frames);
    failures += t.metrics.success ? 0 : 1;
    report.motions.push_back(t.metrics);
    report.tick_seconds.insert(report.tick_seconds.end(), t.tick_seconds.begin(), t.tick_seconds.end());
  }
  progress(motions.size(), motions.size(), "done", failures);
  std::fputs(report_table(report).c_str(), stdout);
  if (r.json_path) write_json(*r.json_path, report_json(report));
}

}  // namespace

int main(int argc, char** argv) {
  bool parsing = true;  // a bad command line (an option or its value out of range) exits 2, a failed run 1
  try {
    if (argc == 2 && std::string(argv[1]) == "--help") {
      std::puts(kUsage);
      return 0;
    }
    const Args args(argc, argv, {"policy", "motions", "env", "seed", "max-seconds", "json", "obs-noise-level",
                                     "policy-latency-ms", "dr-terms", "obs-noise-terms", "sampling", "oracle-reference"});
    const EvalRun r = parse_run(args);
    parsing = false;
    run(r);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nhdc-eval: %s\n", e.what());
    return parsing ? 2 : 1;
  }
}
