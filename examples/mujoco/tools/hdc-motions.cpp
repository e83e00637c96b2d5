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

namespace fs = std::filesystem;
using hdc::sim::GeneratedMotion;
using hdc::sim::MotionGenerator;

namespace {

[[noreturn]] void usage_error(const std::string& msg) {
  std::fprintf(stderr, "hdc-motions: %s (see --help)\n", msg.c_str());
  std::exit(2);
}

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

long parse_long(const std::string& flag, const std::string& v, long lo, long hi) {
  try {
    std::size_t pos = 0;
    const long x = std::stol(v, &pos);
    if (pos != v.size() || x < lo || x > hi) throw std::out_of_range("range");
    return x;
  } catch (const std::exception&) {
    usage_error(flag + " expects an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + v + "'");
  }
}

double parse_double(const std::string& flag, const std::string& v) {
  try {
    std::size_t pos = 0;
    const double x = std::stod(v, &pos);
    if (pos != v.size()) throw std::invalid_argument("trailing");
    return x;
  } catch (const std::exception&) {
    usage_error(flag + " expects a number, got '" + v + "'");
  }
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
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (a == "--list-families") {
      for (const auto& f : hdc::sim::motion_families()) {
        const auto& h = hdc::sim::holdout_families();
        std::printf("%s%s\n", f.c_str(), std::find(h.begin(), h.end(), f) != h.end() ? "  (holdout)" : "");
      }
      return 0;
    } else if (a == "--out") out_dir = value();
    else if (a == "--count") count = parse_long(a, value(), 1, 1000000);
    else if (a == "--seed") seed = static_cast<uint64_t>(parse_long(a, value(), 0, 0x7fffffffffffffffL));
    else if (a == "--split") split_name = value();
    else if (a == "--families") families = split_csv(value());
    else if (a == "--min-seconds") opt.min_seconds = parse_double(a, value());
    else if (a == "--max-seconds") opt.max_seconds = parse_double(a, value());
    else if (a == "--jobs") jobs = parse_long(a, value(), 1, 256);
    else if (a == "--robot") robot = value();
    else if (a == "--scene") scene = value();
    else usage_error("unknown argument '" + a + "'");
  }
  if (out_dir.empty()) usage_error("--out DIR is required");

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
