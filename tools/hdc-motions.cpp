// hdc-motions — procedural reference motions for the H1 (LAFAN1 H1 CSV schema, 30 fps).
// `hdc-motions --help` lists the options (docs/tools.md, docs/motions.md).
//
// Writes DIR/<name>.csv per motion and DIR/manifest.json (family, parameters and measured
// quality of every motion). --artifacts F (0..1, default 0) writes that fraction of the kept
// motions (chosen from the seed and the index) as raw references with retargeting artifacts
// (motion_artifacts.h: frozen root, unsupported leg motion, jitter, limit overshoot, abrupt start,
// 24/30/60/120 fps); their manifest entries carry "fps" and "artifacts" (what was applied, foot
// slide and lift by FK). With 0 the output is what it was without the flag. Motions that fail a validity check after all retries are not
// written; they are listed under "rejected" and further indices are drawn until N are kept.
// DIR must be new or empty; --overwrite replaces an earlier hdc-motions output (removes the
// CSVs its manifest lists and the manifest), and refuses a folder with any other file, so a
// stale motion never sits next to a manifest that does not list it. While it runs, DIR holds a
// manifest with "complete": false (the tools refuse to evaluate such a folder).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "hdc/error.h"
#include "hdc/kinematics.h"
#include "hdc/motion.h"
#include "hdc/rng.h"
#include "hdc/robot.h"
#include "motion_artifacts.h"
#include "motion_gen.h"
#include "tool_support.h"

namespace fs = std::filesystem;
using hdc::sim::GeneratedMotion;
using hdc::sim::MotionGenerator;

namespace {

std::vector<std::string> split_csv(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

// What motion_artifacts applied, for the manifest.
nlohmann::json artifacts_json(const hdc::sim::MotionArtifactReport& a) {
  return {{"trimmed_s", a.trimmed_s},
          {"source_fps", a.source_fps},
          {"fps", a.fps},
          {"frozen_root", a.frozen_root ? nlohmann::json(a.frozen_root_at) : nlohmann::json(false)},
          {"leg_motion", a.leg_motion},
          {"leg_scale", a.leg_scale},
          {"target_foot_slide_m", a.target_foot_slide_m},
          {"jitter_rad", a.jitter_rad},
          {"overshoot_joints", a.overshoot_joints},
          {"max_overshoot_rad", a.max_overshoot_rad},
          {"max_foot_slide_m", a.max_foot_slide_m},
          {"max_foot_lift_m", a.max_foot_lift_m}};
}

nlohmann::json motion_json(const GeneratedMotion& g, int index) {
  nlohmann::json segs = nlohmann::json::array();
  std::vector<std::string> fams;
  for (const auto& s : g.segments) {
    nlohmann::json p = nlohmann::json::object();
    for (const auto& kv : s.params) p[kv.first] = kv.second;
    segs.push_back({{"family", s.family}, {"start_s", s.start}, {"end_s", s.end}, {"params", p}});
    if (std::find(fams.begin(), fams.end(), s.family) == fams.end()) fams.push_back(s.family);
  }
  const auto& q = g.quality;
  return {{"file", g.name + ".csv"},
          {"name", g.name},
          {"index", index},
          {"seed", g.seed},
          {"family", g.segments.front().family},
          {"families", fams},
          {"duration_s", g.duration},
          {"frames", g.clip.num_frames()},
          {"segments", segs},
          {"quality",
           {{"ok", q.ok},
            {"attempts", q.attempts},
            {"amplitude_scale", q.amplitude_scale},
            {"tempo_scale", q.tempo_scale},
            {"max_foot_error_mm", q.max_foot_error_m * 1000},
            {"max_foot_rot_rad", q.max_foot_rot_rad},
            {"min_com_margin_mm", q.min_com_margin_m * 1000},
            {"min_zmp_margin_mm", q.min_zmp_margin_m * 1000},
            {"min_arm_clearance_mm", q.min_clearance_m * 1000},
            {"max_velocity_ratio", q.max_velocity_ratio},
            {"failure", q.failure}}}};
}

// What the command line asks for.
struct MotionsRun {
  std::string out_dir, robot, scene;  // robot, scene: --robot, --scene or the shipped H1's
  long count = 10, jobs = 1;
  uint64_t seed = 0;
  std::string split_name = "train";
  bool overwrite = false;
  std::vector<std::string> families;
  hdc::sim::MotionGenOptions opt;
  double artifacts = 0;  // --artifacts: the fraction of motions written with artifacts
};

MotionsRun parse_run(const hdc::sim::Args& args) {
  MotionsRun r;
  r.out_dir = args.get("out");
  r.count = args.get_long("count", r.count, 1, 1000000);
  r.seed = args.get_u64("seed", r.seed);
  r.split_name = args.get_or("split", r.split_name);
  if (args.has("families")) r.families = split_csv(args.get("families"));
  r.opt.min_seconds = args.get_double_in("min-seconds", r.opt.min_seconds, 1, 600);  // MotionGenOptions' range
  r.opt.max_seconds = args.get_double_in("max-seconds", r.opt.max_seconds, 1, 600);
  r.jobs = args.get_long("jobs", r.jobs, 1, 256);
  r.artifacts = args.get_double_in("artifacts", r.artifacts, 0, 1);
  r.overwrite = args.has("overwrite");
  (void)hdc::sim::parse_motion_split(r.split_name);  // the values checked here: a usage error, not a failed run
  r.opt.validate();
  for (const auto& f : r.families) {
    const auto& all = hdc::sim::motion_families();
    if (std::find(all.begin(), all.end(), f) == all.end())
      throw hdc::Error(hdc::Status::InvalidArgument, "unknown family '" + f + "' (see --list-families)");
  }
  r.robot = args.has("robot") ? args.get("robot") : hdc::sim::default_spec_path();
  r.scene = args.has("scene") ? args.get("scene") : hdc::sim::default_scene_path();
  return r;
}

std::vector<hdc::cli::Option> options() {
  using hdc::cli::num;
  const hdc::sim::MotionGenOptions d;
  return {
      {"out", "DIR", "the output folder, new or empty (required unless --list-families)"},
      {"count", "N", "motions to write, in [1, 1000000]", "10"},
      {"seed", "S", "seed of the motion set, an integer >= 0", "0"},
      {"split", "SPLIT", "train, val or holdout (holdout: the held-out families only)", "train"},
      {"families", "A,B,...", "only these motion families (see --list-families)", "the split's"},
      {"min-seconds", "T", "shortest motion [s], in [1, 600]", num(d.min_seconds)},
      {"max-seconds", "T", "longest motion [s], in [1, 600]", num(d.max_seconds)},
      {"jobs", "J", "generating threads, in [1, 256]", "1"},
      {"artifacts", "FRACTION", "that fraction of the motions written with retargeting artifacts, in [0, 1] (docs/motions.md)",
       "0"},
      {"robot", "SPEC.json", "robot spec", "the shipped robots/h1/h1.json"},
      {"scene", "MJCF.xml", "MuJoCo scene", "the shipped robots/h1/h1.xml"},
      {"list-families", "", "print the motion families and exit"},
      {"overwrite", "", "replace an earlier hdc-motions output in --out (removes the CSVs its manifest lists and the manifest)"},
  };
}

void list_families() {
  for (const auto& f : hdc::sim::motion_families()) {
    const auto& h = hdc::sim::holdout_families();
    const auto& o = hdc::sim::opt_in_families();
    std::printf("%s%s\n", f.c_str(),
                std::find(h.begin(), h.end(), f) != h.end()   ? "  (holdout)"
                : std::find(o.begin(), o.end(), f) != o.end() ? "  (opt-in: --families)"
                                                              : "");
  }
}

// The motions kept (their CSVs written) and those rejected, in index order.
struct MotionSet {
  nlohmann::json kept = nlohmann::json::array(), rejected = nlohmann::json::array();
  long n_kept = 0;
  double seconds = 0;  // of motion kept
  long n_artifacts = 0;
};

// A generated motion and, when it was chosen for them, its version with artifacts.
struct Generated {
  GeneratedMotion g;
  std::optional<hdc::sim::ArtifactMotion> art;
};

// Whether motion `index` gets artifacts: a draw from (seed, index) below the fraction.
bool wants_artifacts(const MotionsRun& r, long index) {
  if (r.artifacts <= 0) return false;
  hdc::Rng rng(r.seed ^ (0xa27f1c5d3b9e6041ULL + static_cast<uint64_t>(index) * 0x9e3779b97f4a7c15ULL));
  return rng.uniform() < r.artifacts;
}

// Motions `first` .. `first + batch - 1`, spread over the generators (one per thread).
std::vector<Generated> generate_batch(const MotionsRun& r, hdc::sim::MotionSplit split,
                                     std::vector<std::unique_ptr<MotionGenerator>>& gens,
                                     const std::shared_ptr<const hdc::RobotModel>& robot, long first, long batch) {
  std::vector<Generated> res(static_cast<std::size_t>(batch));
  std::atomic<long> cursor{0};
  std::mutex err_mu;
  std::string err;
  auto work = [&](MotionGenerator* g) {
    for (long b; (b = cursor++) < batch;) {
      try {
        Generated& out = res[static_cast<std::size_t>(b)];
        out.g = g->generate(r.seed, split, static_cast<int>(first + b), r.families);
        if (out.g.quality.ok && wants_artifacts(r, first + b))
          out.art = hdc::sim::apply_motion_artifacts(out.g.clip, robot, out.g.seed);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lk(err_mu);
        err = e.what();
      }
    }
  };
  std::vector<std::thread> th;
  for (long j = 1; j < std::min(r.jobs, batch); ++j) th.emplace_back(work, gens[static_cast<std::size_t>(j)].get());
  work(gens[0].get());
  for (auto& t : th) t.join();
  if (!err.empty()) throw hdc::Error(hdc::Status::Internal, err);
  return res;
}

// Generates until `count` motions passed the checks (or 3 count + 10 indices were tried),
// writing each kept motion's CSV. Batches in index order keep the result independent of --jobs.
MotionSet generate_set(const MotionsRun& r, hdc::sim::MotionSplit split,
                       std::vector<std::unique_ptr<MotionGenerator>>& gens,
                       const std::shared_ptr<const hdc::RobotModel>& robot) {
  MotionSet set;
  hdc::cli::Progress progress("hdc-motions");
  long next_index = 0;
  const long max_index = 3 * r.count + 10;
  while (set.n_kept < r.count && next_index < max_index) {
    const long batch = std::min(r.count - set.n_kept, max_index - next_index);
    const std::vector<Generated> res = generate_batch(r, split, gens, robot, next_index, batch);
    for (long b = 0; b < batch; ++b) {
      const auto& [g, art] = res[static_cast<std::size_t>(b)];
      const int index = static_cast<int>(next_index + b);
      if (g.quality.ok && set.n_kept < r.count) {
        const hdc::MotionClip& clip = art ? art->clip : g.clip;
        hdc::write_motion_csv((fs::path(r.out_dir) / (g.name + ".csv")).string(), clip);
        nlohmann::json entry = motion_json(g, index);
        if (art) {  // the file written: its rate, length and what was done to it
          entry["fps"] = clip.fps;
          entry["frames"] = clip.num_frames();
          entry["duration_s"] = clip.duration();
          entry["artifacts"] = artifacts_json(art->report);
          ++set.n_artifacts;
        }
        set.kept.push_back(entry);
        set.seconds += art ? clip.duration() : g.duration;
        ++set.n_kept;
      } else if (!g.quality.ok) {
        set.rejected.push_back({{"index", index}, {"name", g.name}, {"failure", g.quality.failure}});
      }
    }
    next_index += batch;
    progress.update(set.n_kept, r.count, r.split_name + ": kept, " + std::to_string(set.rejected.size()) + " rejected");
  }
  return set;
}

nlohmann::json manifest_json(const MotionsRun& r, hdc::sim::MotionSplit split, const MotionSet& set, double wall) {
  const auto& opt = r.opt;
  nlohmann::json m = {{"format", "hdc-motions-v1"},
          {"split", r.split_name},
          {"seed", r.seed},
          {"fps", opt.fps},
          {"robot", fs::path(r.robot).filename().string()},
          {"scene", fs::path(r.scene).filename().string()},
          {"families", r.families.empty() ? hdc::sim::split_families(split) : r.families},
          {"holdout_families", hdc::sim::holdout_families()},
          {"options",
           {{"min_seconds", opt.min_seconds},
            {"max_seconds", opt.max_seconds},
            {"com_margin_m", opt.com_margin},
            {"zmp_margin_m", opt.zmp_margin},
            {"clearance_m", opt.clearance},
            {"velocity_fraction", opt.velocity_fraction},
            {"max_foot_error_m", opt.max_foot_error},
            {"max_attempts", opt.max_attempts}}},
          {"count", set.n_kept},
          {"total_seconds", set.seconds},
          {"generation_wall_s", wall},
          {"motions", set.kept},
          {"rejected", set.rejected}};
  if (r.artifacts > 0) {  // absent without the flag: the manifest stays what it was
    m["options"]["artifacts_fraction"] = r.artifacts;
    m["artifact_motions"] = set.n_artifacts;
  }
  return m;
}

// Writes DIR/manifest.json through a temporary file, so that it is never half-written.
void write_manifest(const std::string& dir, const nlohmann::json& m) {
  const fs::path tmp = fs::path(dir) / "manifest.json.tmp", path = fs::path(dir) / "manifest.json";
  {
    std::ofstream mf(tmp);
    mf << m.dump(1) << "\n";
    if (!mf) throw hdc::Error(hdc::Status::IO, "cannot write " + tmp.string());
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw hdc::Error(hdc::Status::IO, "cannot write " + path.string() + ": " + ec.message());
}

std::string name_list(std::vector<std::string> names) {
  std::sort(names.begin(), names.end());
  std::string out;
  for (std::size_t i = 0; i < names.size() && i < 3; ++i) out += (i ? ", '" : "'") + names[i] + "'";
  if (names.size() > 3) out += " and " + std::to_string(names.size() - 3) + " more";
  return out;
}

// The output folder made ready, before any motion is generated: new or empty, or (with
// --overwrite) an earlier hdc-motions output whose own files (the CSVs its manifest lists, all
// CSVs of an unfinished run, the manifest) are removed; any other entry is refused by name.
// Leaves a manifest with "complete": false until the run's own replaces it.
void prepare_output(const MotionsRun& r) {
  const fs::path dir(r.out_dir);
  std::error_code ec;
  if (fs::exists(fs::symlink_status(dir, ec)) && !fs::is_directory(dir, ec))
    throw hdc::Error(hdc::Status::IO, "output '" + r.out_dir + "' exists and is not a directory");
  std::vector<std::string> entries;
  if (fs::is_directory(dir, ec))
    for (const auto& e : fs::directory_iterator(dir, ec)) entries.push_back(e.path().filename().string());
  if (ec && ec != std::errc::no_such_file_or_directory) throw hdc::Error(hdc::Status::IO, "cannot list output folder '" + r.out_dir + "': " + ec.message());
  if (!entries.empty()) {
    if (!r.overwrite)
      throw hdc::Error(hdc::Status::InvalidArgument,
                       "output folder " + r.out_dir + " is not empty (" + name_list(entries) +
                           "); use --overwrite to replace an earlier hdc-motions output, or another --out");
    const fs::path mpath = dir / "manifest.json";
    if (!fs::exists(fs::symlink_status(mpath, ec)))
      throw hdc::Error(hdc::Status::InvalidArgument, "output folder " + r.out_dir +
                                                         " has no manifest.json: not an hdc-motions output, not overwritten");
    const hdc::sim::MotionsManifest m = hdc::sim::read_motions_manifest(mpath.string());
    const std::set<std::string> listed(m.files.begin(), m.files.end());
    std::vector<std::string> foreign;
    for (const auto& n : entries) {
      const bool csv = n.size() > 4 && n.compare(n.size() - 4, 4, ".csv") == 0;
      if (!(n == "manifest.json" || n == "manifest.json.tmp" || listed.count(n) || (!m.complete && csv)))
        foreign.push_back(n);
    }
    if (!foreign.empty())
      throw hdc::Error(hdc::Status::InvalidArgument, "output folder " + r.out_dir + " holds " + name_list(foreign) +
                                                         ", not listed in its manifest.json; not overwritten "
                                                         "(remove them or use another --out)");
    for (const auto& n : entries) {
      fs::remove(dir / n, ec);
      if (ec) throw hdc::Error(hdc::Status::IO, "cannot remove " + (dir / n).string() + ": " + ec.message());
    }
  }
  fs::create_directories(dir);
  write_manifest(r.out_dir, {{"format", "hdc-motions-v1"}, {"complete", false}, {"motions", nlohmann::json::array()}});
}

// The whole run: checks, the motions, DIR/manifest.json. 1 when fewer than --count passed.
int run(const MotionsRun& r) {
  const hdc::sim::MotionGenOptions& opt = r.opt;
  const auto split = hdc::sim::parse_motion_split(r.split_name);
  const hdc::RobotSpec spec = hdc::RobotSpec::load(r.robot);
  // One generator per thread (each owns its MuJoCo data); a bad scene fails here, before the
  // output folder is touched.
  std::vector<std::unique_ptr<MotionGenerator>> gens;
  for (long j = 0; j < r.jobs; ++j) gens.push_back(std::make_unique<MotionGenerator>(spec, r.scene, opt));
  // FK for the artifacts' foot slide (shared by the threads; each builds its own workspace).
  const std::shared_ptr<const hdc::RobotModel> robot = r.artifacts > 0 ? hdc::RobotModel::load(r.robot) : nullptr;
  prepare_output(r);
  const auto t0 = std::chrono::steady_clock::now();
  const MotionSet set = generate_set(r, split, gens, robot);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  write_manifest(r.out_dir, manifest_json(r, split, set, wall));
  std::printf("hdc-motions: wrote %ld motions (%.0f s of motion, %zu rejected) to %s in %.1f s\n", set.n_kept,
              set.seconds, set.rejected.size(), r.out_dir.c_str(), wall);
  if (set.n_kept < r.count) {
    std::fprintf(stderr, "hdc-motions: only %ld of %ld motions passed the checks\n", set.n_kept, r.count);
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  hdc::cli::Args args("hdc-motions", "Procedural reference motions for the H1 (LAFAN1 H1 CSV schema, 30 fps) and their manifest.json.",
                      options(),
                      "exit status: 0 written, 1 the run failed (a bad file, I/O, fewer motions than --count passed the "
                      "checks), 2 a usage error");
  MotionsRun r;
  bool list = false;
  return hdc::cli::run_main(
      args, argc, argv,
      [&] {
        list = args.has("list-families");
        if (!list) r = parse_run(args);
      },
      [&] {
        if (!list) return run(r);
        list_families();
        return hdc::cli::kExitOk;
      });
}
