// hdc-motions — procedural reference motions for the H1 (LAFAN1 H1 CSV schema, 30 fps).
//
//   hdc-motions --out DIR [--count N] [--seed S] [--split train|val|holdout]
//               [--families a,b,...] [--min-seconds 5] [--max-seconds 60] [--jobs J]
//               [--robot robots/h1/h1.json] [--scene robots/h1/h1.xml] [--list-families]
//
// Writes DIR/<name>.csv per motion and DIR/manifest.json (family, parameters and measured
// quality of every motion). Motions that fail a validity check after all retries are not
// written; they are listed under "rejected" and further indices are drawn until N are kept.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "hdc/error.h"
#include "hdc/motion.h"
#include "hdc/robot.h"
#include "motion_gen.h"
#include "tool_support.h"

namespace fs = std::filesystem;
using hdc::sim::GeneratedMotion;
using hdc::sim::MotionGenerator;

namespace {

const char* kHelp =
    "usage: hdc-motions --out DIR [--count N] [--seed S] [--split train|val|holdout]\n"
    "                   [--families a,b,...] [--min-seconds 5] [--max-seconds 60] [--jobs J]\n"
    "                   [--robot SPEC.json] [--scene MJCF.xml] [--list-families]\n";

std::vector<std::string> split_csv(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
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

}  // namespace

int main(int argc, char** argv) {
  std::string out_dir, robot = std::string(HDC_ROBOTS_DIR) + "/h1/h1.json", scene = std::string(HDC_ROBOTS_DIR) + "/h1/h1.xml";
  long count = 10, jobs = 1;
  uint64_t seed = 0;
  std::string split_name = "train";
  std::vector<std::string> families;
  hdc::sim::MotionGenOptions opt;
  if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  try {
    const hdc::sim::Args args(argc, argv,
                              {"out", "count", "seed", "split", "families", "min-seconds", "max-seconds", "jobs", "robot",
                               "scene"},
                              {"list-families"});
    if (args.has("list-families")) {
      for (const auto& f : hdc::sim::motion_families()) {
        const auto& h = hdc::sim::holdout_families();
        std::printf("%s%s\n", f.c_str(), std::find(h.begin(), h.end(), f) != h.end() ? "  (holdout)" : "");
      }
      return 0;
    }
    out_dir = args.get("out");
    count = args.get_long("count", count, 1, 1000000);
    seed = args.get_u64("seed", seed);
    split_name = args.get_or("split", split_name);
    if (args.has("families")) families = split_csv(args.get("families"));
    opt.min_seconds = args.get_double_or("min-seconds", opt.min_seconds);
    opt.max_seconds = args.get_double_or("max-seconds", opt.max_seconds);
    jobs = args.get_long("jobs", jobs, 1, 256);
    robot = args.get_or("robot", robot);
    scene = args.get_or("scene", scene);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hdc-motions: %s (see --help)\n", e.what());
    return 2;
  }

  try {
    const auto split = hdc::sim::parse_motion_split(split_name);
    opt.validate();
    const hdc::RobotSpec spec = hdc::RobotSpec::load(robot);
    if (!families.empty()) {
      const auto& all = hdc::sim::motion_families();
      for (const auto& f : families)
        if (std::find(all.begin(), all.end(), f) == all.end())
          throw hdc::Error(hdc::Status::InvalidArgument, "unknown family '" + f + "' (see --list-families)");
    }
    fs::create_directories(out_dir);

    // One generator per thread (each owns its MuJoCo data).
    std::vector<std::unique_ptr<MotionGenerator>> gens;
    for (long j = 0; j < jobs; ++j) gens.push_back(std::make_unique<MotionGenerator>(spec, scene, opt));

    const auto t0 = std::chrono::steady_clock::now();
    nlohmann::json kept = nlohmann::json::array(), rejected = nlohmann::json::array();
    long next_index = 0, n_kept = 0;
    double seconds = 0;
    const long max_index = 3 * count + 10;
    // Batches in index order keep the result independent of --jobs.
    while (n_kept < count && next_index < max_index) {
      const long batch = std::min(count - n_kept, max_index - next_index);
      std::vector<GeneratedMotion> res(static_cast<std::size_t>(batch));
      std::atomic<long> cursor{0};
      std::mutex err_mu;
      std::string err;
      auto work = [&](MotionGenerator* g) {
        for (long b; (b = cursor++) < batch;) {
          try {
            res[static_cast<std::size_t>(b)] = g->generate(seed, split, static_cast<int>(next_index + b), families);
          } catch (const std::exception& e) {
            std::lock_guard<std::mutex> lk(err_mu);
            err = e.what();
          }
        }
      };
      std::vector<std::thread> th;
      for (long j = 1; j < std::min(jobs, batch); ++j) th.emplace_back(work, gens[static_cast<std::size_t>(j)].get());
      work(gens[0].get());
      for (auto& t : th) t.join();
      if (!err.empty()) throw hdc::Error(hdc::Status::Internal, err);
      for (long b = 0; b < batch; ++b) {
        const auto& g = res[static_cast<std::size_t>(b)];
        const int index = static_cast<int>(next_index + b);
        if (g.quality.ok && n_kept < count) {
          hdc::write_motion_csv((fs::path(out_dir) / (g.name + ".csv")).string(), g.clip);
          kept.push_back(motion_json(g, index));
          seconds += g.duration;
          ++n_kept;
        } else if (!g.quality.ok) {
          rejected.push_back({{"index", index}, {"name", g.name}, {"failure", g.quality.failure}});
        }
      }
      next_index += batch;
      std::fprintf(stderr, "\rhdc-motions %s: %ld/%ld kept, %zu rejected", split_name.c_str(), n_kept, count,
                   rejected.size());
    }
    std::fprintf(stderr, "\n");
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    nlohmann::json manifest = {
        {"format", "hdc-motions-v1"},
        {"split", split_name},
        {"seed", seed},
        {"fps", opt.fps},
        {"robot", fs::path(robot).filename().string()},
        {"scene", fs::path(scene).filename().string()},
        {"families", families.empty() ? hdc::sim::split_families(split) : families},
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
        {"count", n_kept},
        {"total_seconds", seconds},
        {"generation_wall_s", wall},
        {"motions", kept},
        {"rejected", rejected}};
    std::ofstream mf(fs::path(out_dir) / "manifest.json");
    mf << manifest.dump(1) << "\n";
    if (!mf) throw hdc::Error(hdc::Status::IO, "cannot write " + (fs::path(out_dir) / "manifest.json").string());
    std::printf("hdc-motions: wrote %ld motions (%.0f s of motion, %zu rejected) to %s in %.1f s\n", n_kept, seconds,
                rejected.size(), out_dir.c_str(), wall);
    if (n_kept < count) {
      std::fprintf(stderr, "hdc-motions: only %ld of %ld motions passed the checks\n", n_kept, count);
      return 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hdc-motions: %s\n", e.what());
    return 1;
  }
  return 0;
}
