// hdc-collect — oracle rollouts in MuJoCo → an offline dataset (hdc-dataset-v1, docs/data.md).
// `hdc-collect --help` lists the options (docs/tools.md).
//
// DIR holds motion CSVs (all *.csv, sorted by name; in a folder with hdc-motions' manifest.json
// exactly the files it lists). Rerunning with the same settings resumes: finished shards are
// kept, the rest is collected. An --out folder with other settings, or with files a collection
// does not write, is refused; --overwrite replaces a dataset (removing only manifest.json and
// shard-*), it never removes a foreign file.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "cli.h"
#include "collect.h"
#include "hdc/error.h"
#include "tool_support.h"

namespace fs = std::filesystem;

namespace {

// What the command line asks for.
struct CollectRun {
  std::string motions_dir, out_dir, stage;
  hdc::sim::CollectOptions opt;
};

std::vector<hdc::cli::Option> options() {
  using hdc::cli::num;
  const hdc::sim::CollectOptions d;
  return {
      {"motions", "DIR", "the motion folder: its manifest.json's files (hdc-motions), else every *.csv", "", true},
      {"out", "DIR", "the dataset folder (a rerun with the same settings resumes it)", "", true},
      {"stage", "STAGE", "pretrain or posttrain (the stage's action and observation noise)", "", true},
      {"seed", "S", "seed of the episodes' DR samples and noise, an integer >= 0", std::to_string(d.seed)},
      {"jobs", "J", "collecting threads, in [1, 256]", std::to_string(d.jobs)},
      {"episodes-per-shard", "K", "episodes per shard folder, in [1, 1000000]", std::to_string(d.episodes_per_shard)},
      {"repeats", "R", "episodes per motion (each its own DR sample), in [1, 10000]", std::to_string(d.repeats)},
      {"max-episodes", "N", "stop after N episodes, in [0, 100000000]; 0: motions x repeats", std::to_string(d.max_episodes)},
      {"max-seconds", "T", "cut episodes to T seconds: 0 (the whole motion) or [0.1, 86400]", num(d.max_seconds)},
      {"action-noise", "RAD", "per-episode action noise bound, in [-1, 0.5]; < 0: the stage's (pretrain 0.05, posttrain 0)",
       num(d.action_noise_max)},
      {"action-noise-tau", "S", "correlation time of the action noise [s], in [0, 60]; 0: white", num(d.action_noise_tau)},
      {"obs-noise-level", "L", "observation noise level, in [-1, 10]; < 0: the stage's (pretrain 0, posttrain 1)",
       num(d.obs_noise_level)},
      {"no-dr", "", "no domain randomization (the nominal robot)"},
      {"no-pushes", "", "no pushes"},
      {"push-max-vel", "V", "push strength |dv| per horizontal axis [m/s], in [0, 5]", num(d.push_max_vel)},
      {"dr-range", "NAME=LO:HI,...", "DR ranges to change: friction, mass, gain, latency_ms, com_offset=0:HI", "the data ranges"},
      {"executor", "F.safetensors", "a model acts in the loop (the oracle still labels), DAgger-style", "the oracle acts"},
      {"executor-mix", "B", "share of the executor's action in the executed targets, in (0, 1]", num(d.executor_mix)},
      {"sensing-oracle", "", "the sensing oracle labels: it acts on the stage's sensor noise, and the observations' state terms are its readings"},
      {"drop-fallen", "", "drop the episodes in which the robot fell"},
      {"fall-trim-s", "S", "seconds dropped before a fall, in [0, 60]", num(d.fall_trim_s)},
      {"robot", "SPEC.json", "robot spec", "the shipped robots/h1/h1.json"},
      {"scene", "MJCF.xml", "MuJoCo scene", "the shipped robots/h1/h1.xml"},
      {"overwrite", "", "replace the dataset in --out instead of resuming it (removes only manifest.json and shard-*)"},
  };
}

CollectRun parse_run(const hdc::sim::Args& args) {
  CollectRun r;
  hdc::sim::CollectOptions& opt = r.opt;
  r.motions_dir = args.get("motions");
  r.out_dir = args.get("out");
  r.stage = args.get("stage");
  opt.seed = args.get_u64("seed", opt.seed);
  // Every number with its range, checked here (docs/reliability.md, "Value ranges"); a negative
  // --action-noise / --obs-noise-level means the stage default, --max-seconds 0 the whole motion.
  opt.jobs = args.get_int("jobs", opt.jobs, 1, 256);
  opt.episodes_per_shard = args.get_int("episodes-per-shard", opt.episodes_per_shard, 1, 1000000);
  opt.repeats = args.get_int("repeats", opt.repeats, 1, 10000);
  opt.max_episodes = args.get_int("max-episodes", opt.max_episodes, 0, 100000000);
  opt.max_seconds = args.get_double_in("max-seconds", opt.max_seconds, 0, hdc::sim::kMaxMaxSeconds);
  if (opt.max_seconds > 0 && opt.max_seconds < hdc::sim::kMinMaxSeconds)
    throw hdc::Error(hdc::Status::InvalidArgument, "--max-seconds needs 0 (the whole motion) or a number in [0.1, 86400], got '" +
                                                       args.get("max-seconds") + "'");
  opt.action_noise_max = args.get_double_in("action-noise", opt.action_noise_max, -1, 0.5);
  opt.action_noise_tau = args.get_double_in("action-noise-tau", opt.action_noise_tau, 0, 60);
  opt.obs_noise_level = args.get_double_in("obs-noise-level", opt.obs_noise_level, -1, 10);
  opt.push_max_vel = args.get_double_in("push-max-vel", opt.push_max_vel, 0, 5);
  opt.fall_trim_s = args.get_double_in("fall-trim-s", opt.fall_trim_s, 0, 60);
  opt.spec_path = args.get_or("robot", opt.spec_path);
  opt.scene_path = args.get_or("scene", opt.scene_path);
  opt.dr_range = args.get_or("dr-range", opt.dr_range);
  if (!opt.dr_range.empty()) (void)hdc::sim::DrRanges::data().with_ranges(opt.dr_range);  // each term's range, at parse time
  opt.executor = args.get_or("executor", opt.executor);
  opt.executor_mix = args.get_double_in("executor-mix", opt.executor_mix, 0, 1);  // 0 is refused by validate()
  if (args.has("no-dr")) opt.domain_randomization = false;
  if (args.has("no-pushes")) opt.pushes = false;
  if (args.has("drop-fallen")) opt.drop_fallen = true;
  if (args.has("sensing-oracle")) opt.sensing_oracle = true;
  if (args.has("overwrite")) opt.overwrite = true;
  opt.stage = hdc::sim::parse_collect_stage(r.stage);
  opt.validate();
  return r;
}

// The collection with its progress, then its one-line summary.
int run(CollectRun r) {
  // The tools' one listing: by the folder's manifest when it has one, a non-regular *.csv an error.
  const std::vector<hdc::sim::MotionFile> listed = hdc::sim::list_motion_files(r.motions_dir);
  const std::vector<std::string> files = hdc::sim::motion_paths(listed);
  for (const auto& f : listed) r.opt.motion_fps.push_back(f.fps);  // each motion at its manifest's rate
  hdc::cli::Progress progress("hdc-collect");
  const auto res = hdc::sim::collect_dataset(files, r.out_dir, r.opt, [&](const hdc::sim::CollectProgress& p) {
    char text[128];
    std::snprintf(text, sizeof text, "episodes  %ld frames  %.0f frames/s  %.0f s", p.frames,
                  p.elapsed_s > 0 ? p.frames / p.elapsed_s : 0.0, p.elapsed_s);
    progress.update(p.episodes_done, p.episodes_total, text);
  });
  long resumed = 0;
  for (const auto& s : res.shards) resumed += s.resumed ? 1 : 0;
  std::printf("hdc-collect: %s: %ld frames, %ld episodes (%ld fell, %ld dropped) in %zu shards (%ld resumed); "
              "%ld frames this run in %.1f s = %.0f frames/s with %d jobs -> %s\n",
              r.stage.c_str(), res.frames, res.episodes, res.fallen, res.dropped, res.shards.size(), resumed,
              res.frames_this_run, res.wall_s, res.frames_per_s, r.opt.jobs, r.out_dir.c_str());
  return hdc::cli::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  hdc::cli::Args args("hdc-collect", "Oracle rollouts in MuJoCo recorded as an offline dataset (hdc-dataset-v1, docs/data.md).",
                      options());
  CollectRun r;
  return hdc::cli::run_main(args, argc, argv, [&] { r = parse_run(args); }, [&] { return run(std::move(r)); });
}
