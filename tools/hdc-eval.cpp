// hdc-eval — a folder of reference motions tracked by a policy in MuJoCo: one table row
// (Succ, E_g-mpjpe, E_mpjpe, E_acc, E_vel, policy tick latency) and optionally JSON.
// `hdc-eval --help` lists the options (docs/tools.md, docs/simulation.md).
// Motion i of the (name-sorted) folder runs as episode i of the seed: its own DR sample.
// --max-seconds T scores only the first T seconds of every motion (a shorter protocol).
// --policy-latency-ms MS tells a model with the latency term MS instead of each episode's true
// control latency (a robot's latency is measured once, not known per episode).
// --dr-terms latency|no-latency keeps only the latency / every DR term but the latency (the
// same per-episode draws), to tell their effects apart.
// --oracle-reference raw makes --policy oracle follow the raw reference exactly, without its
// reference conditioner (reference_conditioner.h), to measure what the conditioner does.
// A folder with a manifest.json (hdc-motions') is evaluated by it: a *.csv it does not list is an
// error, as is a *.csv that is not a regular file. Each motion is read at its manifest "fps"
// (per motion, else the top-level one; 30 without a manifest). --json F is checked for writability first.
// A finished evaluation exits 0 whatever its success rate: it is a measurement.
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli.h"
#include "hdc/error.h"
#include "tool_support.h"
#include "track.h"

using namespace hdc::sim;

namespace {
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

// The values first (a bad one is a usage error), then the motion folder and the output.
EvalRun parse_run(const Args& args) {
  EvalRun r;
  r.policy_spec = args.get("policy");
  r.env = parse_env(args.get_or("env", "clean"));
  r.seed = args.get_u64("seed", 0);
  r.sim_options = sim_options_from_args(args);
  r.max_seconds = max_seconds_arg(args);
  r.dr_terms = args.get_or("dr-terms", "all");
  r.obs_noise_terms = args.get_or("obs-noise-terms", "all");
  r.sampling = args.get_or("sampling", "model");
  if (args.has("json")) r.json_path = args.get("json");
  r.files = list_motion_files(args.get("motions"));
  if (r.json_path) check_output_file(*r.json_path, "--json");  // before any simulation, not after it
  return r;
}

// Every motion tracked (motion i as episode i of the seed), the table printed, the JSON written.
int run(const EvalRun& r) {
  ToolSetup setup = make_tool_setup(r.policy_spec, r.files, r.sim_options);
  const std::vector<hdc::ReferenceMotion>& motions = setup.motions;
  Sim& sim = *setup.sim;
  const auto& policy = setup.policy;
  const int max_frames = max_frames_for(r.max_seconds, sim.control_dt());

  EvalReport report{policy->name(), env_name(r.env), r.seed, {}, {}, setup.options.obs_noise_level,
                    setup.options.policy_latency_s, r.dr_terms, r.obs_noise_terms, r.sampling};
  int failures = 0;
  hdc::cli::Progress progress("hdc-eval");
  const long total = static_cast<long>(motions.size());
  for (size_t i = 0; i < motions.size(); ++i) {
    progress.update(static_cast<long>(i), total, "failed " + std::to_string(failures) + "  " + motion_name(r.files[i].path));
    const uint64_t calls0 = policy->denoiser_calls();
    TrackResult t = track_motion(sim, *policy, motions[i], motion_name(r.files[i].path), i, {}, max_frames);
    report.denoiser_calls += policy->denoiser_calls() - calls0;
    failures += t.metrics.success ? 0 : 1;
    report.motions.push_back(t.metrics);
    report.tick_seconds.insert(report.tick_seconds.end(), t.tick_seconds.begin(), t.tick_seconds.end());
  }
  progress.update(total, total, "failed " + std::to_string(failures) + "  done");
  std::fputs(report_table(report).c_str(), stdout);
  if (r.json_path) write_json(*r.json_path, report_json(report));
  return hdc::cli::kExitOk;
}

std::vector<hdc::cli::Option> options() {
  std::vector<hdc::cli::Option> o = {
      shared_option("policy"),
      {"motions", "DIR", "the motion folder: its manifest.json's files (hdc-motions), else every *.csv", "", true}};
  for (const char* n : {"env", "obs-noise-level", "obs-noise-terms", "policy-latency-ms", "oracle-reference", "dr-terms",
                        "sampling", "seed", "max-seconds", "json"})
    o.push_back(shared_option(n));
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  hdc::cli::Args args("hdc-eval",
                      "Tracks every motion of a folder with a policy in MuJoCo (motion i as episode i of the seed) and "
                      "prints one table row.",
                      options(),
                      "exit status: 0 evaluated (whatever the success rate), 1 the run failed (a missing or bad file, "
                      "I/O, the simulation), 2 a usage error");
  EvalRun r;
  return hdc::cli::run_main(args, argc, argv, [&] { r = parse_run(args); }, [&] { return run(r); });
}
