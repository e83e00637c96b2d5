// hdc-eval — a folder of reference motions tracked by a policy in MuJoCo: one table row
// (Succ, E_g-mpjpe, E_mpjpe, E_acc, E_vel, policy tick latency) and optionally JSON.
//
//   hdc-eval --policy FILE.safetensors|oracle|reference_pd --motions DIR
//            [--env clean|dr|dr_noise] [--obs-noise-level L] [--obs-noise-terms T,…] [--policy-latency-ms MS]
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
#include <cstdio>
#include <memory>

#include "hdc/error.h"
#include "tool_support.h"
#include "track.h"

using namespace hdc::sim;

static const char* kUsage =
    "usage: hdc-eval --policy FILE.safetensors|oracle|reference_pd --motions DIR "
    "[--env clean|dr|dr_noise] [--obs-noise-level L] [--obs-noise-terms T,...] [--policy-latency-ms MS] "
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
}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc == 2 && std::string(argv[1]) == "--help") {
      std::puts(kUsage);
      return 0;
    }
    const Args args(argc, argv, {"policy", "motions", "env", "seed", "max-seconds", "json", "obs-noise-level",
                                     "policy-latency-ms", "dr-terms", "obs-noise-terms", "sampling"});
    const std::string policy_spec = args.get("policy");
    const Env env = parse_env(args.get_or("env", "clean"));
    const uint64_t seed = args.get_u64("seed", 0);
    const std::vector<std::string> files = list_motions(args.get("motions"));

    ToolSetup setup = make_tool_setup(policy_spec, files, sim_options_from_args(args));
    const std::vector<hdc::ReferenceMotion>& motions = setup.motions;
    Sim& sim = *setup.sim;
    const auto& policy = setup.policy;
    const int max_frames = max_frames_arg(args, sim.control_dt());

    EvalReport report{policy->name(), env_name(env), seed, {}, {}, setup.options.obs_noise_level,
                      setup.options.policy_latency_s, args.get_or("dr-terms", "all"),
                      args.get_or("obs-noise-terms", "all"), args.get_or("sampling", "model")};
    int failures = 0;
    for (size_t i = 0; i < motions.size(); ++i) {
      progress(i, motions.size(), motion_name(files[i]), failures);
      TrackResult r = track_motion(sim, *policy, motions[i], motion_name(files[i]), i, {}, max_frames);
      failures += r.metrics.success ? 0 : 1;
      report.motions.push_back(r.metrics);
      report.tick_seconds.insert(report.tick_seconds.end(), r.tick_seconds.begin(), r.tick_seconds.end());
    }
    progress(motions.size(), motions.size(), "done", failures);
    std::fputs(report_table(report).c_str(), stdout);
    if (args.has("json")) write_json(args.get("json"), report_json(report));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nhdc-eval: %s\n", e.what());
    return 1;
  }
}
