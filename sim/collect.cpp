// collect.cpp — see collect.h.
#include "collect.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "hdc/error.h"
#include "hdc/kinematics.h"
#include "hdc/motion.h"
#include "obs_noise.h"
#include "hdc/observation.h"
#include "hdc/rng.h"
#include "controller_policy.h"
#include "metrics.h"
#include "oracle_policy.h"
#include "sim.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace hdc::sim {

namespace {

uint64_t mix3(uint64_t a, uint64_t b, uint64_t c) {
  uint64_t z = a + 0x9E3779B97F4A7C15ull * (b + 1) + 0xD1B54A32D192ED03ull * (c + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::string shard_name(long i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "shard-%05ld", i);
  return buf;
}

// The executor as hdc-eval runs it: the stage's observation noise, the true latency.
std::unique_ptr<ControllerPolicy> make_executor(std::shared_ptr<const Model> weights, const std::string& path,
                                                std::shared_ptr<const RobotModel> m, const ReferenceMotion& shape_of,
                                                double obs_level, uint64_t seed) {
  ControllerPolicyOptions po;
  po.obs_noise_level = std::max(0.0, obs_level);
  po.seed = seed;
  return std::make_unique<ControllerPolicy>(std::move(weights), path, std::move(m), shape_of, po);
}

// One thread's simulator, expert, observation builders and (optionally) executor.
struct Worker {
  std::shared_ptr<const RobotModel> model;
  Sim sim;
  Oracle oracle;
  ObservationBuilder b3, bf;
  ObservationNoise n3, nf;
  MotionScorer scorer;
  std::unique_ptr<ControllerPolicy> executor;  // null: the oracle's action is executed
  Eigen::VectorXd targets, executed, learned, lower, upper, noise;

  Worker(std::shared_ptr<const RobotModel> m, std::shared_ptr<const SimModel> sm, const SimOptions& so, double obs_level,
         std::shared_ptr<const Model> executor_model, const std::string& executor_path, const ReferenceMotion& shape_of,
         uint64_t seed)
      : model(m),
        sim(sm, so),
        oracle(sm->model(), oracle_config_for(*sm)),
        b3(m, BodySet::ThreePoint),
        bf(m, BodySet::Full),
        n3(b3.layout(), ObservationNoiseScales{}, std::max(0.0, obs_level)),
        nf(bf.layout(), ObservationNoiseScales{}, std::max(0.0, obs_level)),
        scorer(m->num_bodies(BodySet::Full)) {
    const int nj = m->num_joints();
    if (executor_model) executor = make_executor(std::move(executor_model), executor_path, m, shape_of, obs_level, seed);
    targets.resize(nj);
    executed.resize(nj);
    learned.setZero(nj);
    noise.setZero(nj);
    lower.resize(nj);
    upper.resize(nj);
    for (int j = 0; j < nj; ++j) {
      lower[j] = m->spec().joints[static_cast<std::size_t>(j)].lower;
      upper[j] = m->spec().joints[static_cast<std::size_t>(j)].upper;
    }
  }
};

struct ShardData {
  std::vector<float> o3, of, act, exe;  // exe: the targets sent to the robot (label + action noise)
  std::vector<int64_t> ends;
  json episodes = json::array();
  long fallen = 0, dropped = 0;
};

bool shard_complete(const fs::path& dir, ShardInfo& info) {
  const fs::path meta = dir / "episodes.json";
  if (!fs::exists(meta)) return false;
  try {
    std::ifstream f(meta);
    const json j = json::parse(f);
    info.frames = j.at("frames").get<long>();
    info.episodes = j.at("episodes_kept").get<long>();
    info.fallen = j.at("fallen").get<long>();
    const auto h = read_npy_header((dir / "action.npy").string());
    const auto e = read_npy_header((dir / "episode_ends.npy").string());
    return h.shape.size() == 2 && h.shape[0] == info.frames && e.shape.size() == 1 && e.shape[0] == info.episodes &&
           fs::exists(dir / "obs_3point.npy") && fs::exists(dir / "obs_full.npy");
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

CollectStage parse_collect_stage(const std::string& name) {
  if (name == "pretrain") return CollectStage::Pretrain;
  if (name == "posttrain") return CollectStage::Posttrain;
  throw Error(Status::InvalidArgument, "unknown stage '" + name + "' (pretrain | posttrain)");
}

const char* collect_stage_name(CollectStage s) noexcept { return s == CollectStage::Pretrain ? "pretrain" : "posttrain"; }

double CollectOptions::effective_action_noise() const noexcept {
  if (action_noise_max >= 0) return action_noise_max;
  return stage == CollectStage::Pretrain ? 0.05 : 0.0;
}

double CollectOptions::effective_obs_noise() const noexcept {
  if (obs_noise_level >= 0) return obs_noise_level;
  return stage == CollectStage::Pretrain ? 0.0 : 1.0;
}

void CollectOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(Status::InvalidArgument, "collect: " + m); };
  if (jobs < 1 || jobs > 256) bad("jobs must be in [1, 256]");
  if (episodes_per_shard < 1) bad("episodes_per_shard must be >= 1");
  if (repeats < 1) bad("repeats must be >= 1");
  if (max_episodes < 0) bad("max_episodes must be >= 0");
  if (!(max_seconds >= 0)) bad("max_seconds must be >= 0");
  if (!(effective_action_noise() <= 0.5)) bad("action noise above 0.5 rad");
  if (!(action_noise_tau >= 0 && action_noise_tau <= 60)) bad("action_noise_tau must be in [0, 60] s");
  if (!(effective_obs_noise() <= 10)) bad("observation noise level above 10");
  if (!(fall_trim_s >= 0)) bad("fall_trim_s must be >= 0");
  if (!(push_max_vel >= 0 && push_max_vel <= 5)) bad("push_max_vel must be in [0, 5] m/s");
  if (!(executor_mix > 0 && executor_mix <= 1)) bad("executor_mix must be in (0, 1]");
  if (executor.empty() && executor_mix != 1.0) bad("--executor-mix without --executor");
  if (!dr_range.empty()) {
    if (!domain_randomization) bad("--dr-range with --no-dr");
    (void)DrRanges::data().with_ranges(dr_range);  // a bad spec fails here, naming its item
  }
}

// ---- npy

void write_npy(const std::string& path, const std::string& descr, const std::vector<long>& shape, const void* data,
               std::size_t bytes) {
  // "(N, 71)" style, as numpy writes it.
  std::string pretty = "(";
  for (std::size_t i = 0; i < shape.size(); ++i)
    pretty += std::to_string(shape[i]) + (i + 1 < shape.size() ? ", " : (shape.size() == 1 ? "," : ""));
  pretty += ")";
  std::string header = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + pretty + ", }";
  // Pad with spaces so that magic (6) + version (2) + length (2) + header ends on 64 bytes.
  const std::size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  if (header.size() > 65535) throw Error(Status::Internal, "npy header too long for " + path);
  std::ofstream f(path, std::ios::binary);
  if (!f) throw Error(Status::IO, "cannot create " + path);
  const char magic[8] = {'\x93', 'N', 'U', 'M', 'P', 'Y', 1, 0};
  f.write(magic, 8);
  const auto len = static_cast<uint16_t>(header.size());
  const char lenb[2] = {static_cast<char>(len & 0xff), static_cast<char>(len >> 8)};
  f.write(lenb, 2);
  f.write(header.data(), static_cast<std::streamsize>(header.size()));
  if (bytes) f.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
  f.close();
  if (!f) throw Error(Status::IO, "write failed: " + path);
}

NpyHeader read_npy_header(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(Status::IO, "cannot open " + path);
  char magic[10];
  f.read(magic, 10);
  if (!f || std::memcmp(magic, "\x93NUMPY", 6) != 0) throw Error(Status::Format, path + ": not an .npy file");
  if (magic[6] != 1 || magic[7] != 0)
    throw Error(Status::Format, path + ": npy version " + std::to_string(magic[6]) + "." + std::to_string(magic[7]) +
                                    " (expected 1.0)");
  const std::size_t len = static_cast<unsigned char>(magic[8]) | (static_cast<std::size_t>(static_cast<unsigned char>(magic[9])) << 8);
  std::string h(len, '\0');
  f.read(&h[0], static_cast<std::streamsize>(len));
  if (!f) throw Error(Status::Format, path + ": truncated npy header");
  NpyHeader out;
  out.data_offset = 10 + len;
  if ((out.data_offset % 16) != 0) throw Error(Status::Format, path + ": npy header not 16-byte aligned");
  auto field = [&](const std::string& key) {
    const auto p = h.find("'" + key + "':");
    if (p == std::string::npos) throw Error(Status::Format, path + ": npy header lacks '" + key + "'");
    return p + key.size() + 3;
  };
  std::size_t p = field("descr");
  const auto q1 = h.find('\'', p), q2 = h.find('\'', q1 + 1);
  if (q1 == std::string::npos || q2 == std::string::npos) throw Error(Status::Format, path + ": bad descr");
  out.descr = h.substr(q1 + 1, q2 - q1 - 1);
  p = field("fortran_order");
  out.fortran_order = h.compare(h.find_first_not_of(' ', p), 4, "True") == 0;
  p = field("shape");
  const auto a = h.find('(', p), b = h.find(')', p);
  if (a == std::string::npos || b == std::string::npos) throw Error(Status::Format, path + ": bad shape");
  std::stringstream ss(h.substr(a + 1, b - a - 1));
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto s = item.find_first_not_of(' ');
    if (s == std::string::npos) continue;
    try {
      out.shape.push_back(std::stol(item.substr(s)));
    } catch (const std::exception&) {
      throw Error(Status::Format, path + ": bad shape entry '" + item + "'");
    }
  }
  return out;
}

// ---- collection

CollectResult collect_dataset(const std::vector<std::string>& motion_files, const std::string& out_dir,
                              const CollectOptions& opt, const std::function<void(const CollectProgress&)>& progress) {
  opt.validate();
  if (motion_files.empty()) throw Error(Status::InvalidArgument, "collect: no motion files");
  const std::string spec_path = opt.spec_path.empty() ? std::string(HDC_ROBOTS_DIR) + "/h1/h1.json" : opt.spec_path;
  const std::string scene_path = opt.scene_path.empty() ? default_scene_path() : opt.scene_path;
  auto model = RobotModel::load(spec_path);
  const double dt = model->spec().control_dt;
  // Load every motion once up front: bad files fail before any simulation.
  std::vector<std::shared_ptr<const ReferenceMotion>> motions;
  for (const auto& f : motion_files)
    motions.push_back(std::make_shared<const ReferenceMotion>(ReferenceMotion::load_csv(f, model)));

  const long M = static_cast<long>(motions.size());
  long E = M * opt.repeats;
  if (opt.max_episodes > 0) E = std::min(E, static_cast<long>(opt.max_episodes));
  const long S = (E + opt.episodes_per_shard - 1) / opt.episodes_per_shard;

  SimOptions so;
  so.seed = opt.seed;
  so.dr = opt.domain_randomization ? DrRanges::data() : DrRanges::none();
  if (!opt.pushes) so.dr.push_interval_s = 0.0;
  if (!opt.dr_range.empty()) so.dr = so.dr.with_ranges(opt.dr_range);
  so.dr.push_max_vel = opt.push_max_vel;
  so.obs_noise_level = 0;  // observation noise goes into the recorded observations, below
  auto sim_model = std::make_shared<const SimModel>(scene_path, RobotConfig::from_spec(model->spec()));
  if (std::abs(sim_model->model()->opt.timestep * so.decimation - dt) > 1e-9)
    throw Error(Status::InvalidArgument, "collect: scene timestep × decimation differs from the spec's control_dt");

  json motion_names = json::array();
  for (const auto& f : motion_files) motion_names.push_back(fs::path(f).filename().string());
  json settings = {{"stage", collect_stage_name(opt.stage)},
                   {"seed", opt.seed},
                   {"episodes_per_shard", opt.episodes_per_shard},
                   {"repeats", opt.repeats},
                   {"episodes", E},
                   {"max_seconds", opt.max_seconds},
                   {"action_noise_max_rad", opt.effective_action_noise()},
                   {"obs_noise_level", opt.effective_obs_noise()},
                   {"domain_randomization", opt.domain_randomization},
                   {"pushes", opt.pushes && opt.domain_randomization},
                   {"push_max_vel", opt.push_max_vel},
                   {"fall_trim_s", opt.fall_trim_s},
                   {"drop_fallen", opt.drop_fallen},
                   {"motions", motion_names}};
  // Only when used, so manifests of white-noise datasets stay resumable.
  if (opt.action_noise_tau > 0) settings["action_noise_tau_s"] = opt.action_noise_tau;
  if (!opt.dr_range.empty()) settings["dr_range"] = opt.dr_range;
  std::shared_ptr<const Model> executor_model;  // loaded once, shared by the workers' controllers
  if (!opt.executor.empty()) {
    // Here, so that a bad or mismatched file fails before anything is written.
    executor_model = Model::load(opt.executor);
    (void)check_model_observation(*executor_model, opt.executor, model->spec());
    settings["executor"] = fs::path(opt.executor).filename().string();
    settings["executor_mix"] = opt.executor_mix;
  }

  fs::create_directories(out_dir);
  const fs::path manifest_path = fs::path(out_dir) / "manifest.json";
  if (fs::exists(manifest_path)) {
    std::ifstream f(manifest_path);
    json old;
    try {
      old = json::parse(f);
    } catch (const std::exception& e) {
      throw Error(Status::Format, manifest_path.string() + ": " + e.what());
    }
    if (!old.contains("collect") || !old["collect"].contains("settings") || old["collect"]["settings"] != settings)
      throw Error(Status::InvalidArgument, "collect: " + out_dir +
                                               " holds a dataset collected with other settings; use another --out");
  }

  auto write_manifest = [&](const json& m) {
    const fs::path tmp = fs::path(out_dir) / "manifest.json.tmp";
    {
      std::ofstream f(tmp);
      f << m.dump(1) << "\n";
      if (!f) throw Error(Status::IO, "cannot write " + tmp.string());
    }
    fs::rename(tmp, manifest_path);
  };
  // Record the settings before the first shard, so that an interrupted run resumes only with
  // the same settings.
  if (!fs::exists(manifest_path))
    write_manifest({{"format", "hdc-dataset-v1"}, {"complete", false}, {"stage", collect_stage_name(opt.stage)},
                    {"shards", json::array()}, {"collect", {{"settings", settings}}}});

  CollectResult res;
  res.shards.resize(static_cast<std::size_t>(S));
  std::vector<char> todo(static_cast<std::size_t>(S), 1);
  long total_frames_resumed = 0, episodes_resumed = 0;
  for (long s = 0; s < S; ++s) {
    ShardInfo& info = res.shards[static_cast<std::size_t>(s)];
    info.name = shard_name(s);
    if (shard_complete(fs::path(out_dir) / info.name, info)) {
      info.resumed = true;
      todo[static_cast<std::size_t>(s)] = 0;
      total_frames_resumed += info.frames;
      episodes_resumed += std::min<long>(opt.episodes_per_shard, E - s * opt.episodes_per_shard);
    }
  }

  std::atomic<long> next_shard{0}, frames_done{0}, episodes_done{episodes_resumed};
  std::mutex mu;
  std::exception_ptr error;
  const auto t0 = std::chrono::steady_clock::now();
  const int fall_trim = static_cast<int>(std::lround(opt.fall_trim_s / dt));
  const int d3 = ObservationLayout::make(model->num_joints(), model->num_bodies(BodySet::ThreePoint)).dim;
  const int df = ObservationLayout::make(model->num_joints(), model->num_bodies(BodySet::Full)).dim;
  const int na = model->num_joints();

  auto work = [&]() {
    try {
      std::unique_ptr<Worker> w;
      for (long s; (s = next_shard++) < S;) {
        if (!todo[static_cast<std::size_t>(s)]) continue;
        if (!w)
          w = std::make_unique<Worker>(model, sim_model, so, opt.effective_obs_noise(), executor_model, opt.executor,
                                       *motions[0], opt.seed);
        ShardData sd;
        MotionSample s_or = motions[0]->make_sample(), s_goal = motions[0]->make_sample();
        std::vector<float> r3(static_cast<std::size_t>(d3)), rf(static_cast<std::size_t>(df));
        const long e_begin = s * opt.episodes_per_shard, e_end = std::min(E, e_begin + opt.episodes_per_shard);
        for (long e = e_begin; e < e_end; ++e) {
          const long mi = e % M;
          const ReferenceMotion& ref = *motions[static_cast<std::size_t>(mi)];
          const MotionSample& f0 = ref.frame(0);
          w->sim.reset(f0.root_pos, f0.root_quat, f0.q, f0.qd, static_cast<uint64_t>(e));
          w->oracle.reset(w->sim.data(), w->sim.dr().latency_steps);
          Rng act_rng(mix3(opt.seed, static_cast<uint64_t>(e), 3));
          const double sigma = act_rng.uniform(0.0, opt.effective_action_noise());
          // OU step n <- a n + b σ ξ; a = 0, b = 1 is white noise. Starts from its stationary law.
          const double ou_a = opt.action_noise_tau > 0 ? std::exp(-dt / opt.action_noise_tau) : 0.0;
          const double ou_b = std::sqrt(1.0 - ou_a * ou_a);
          for (int j = 0; j < na; ++j) w->noise[j] = ou_a > 0 ? sigma * act_rng.normal() : 0.0;
          int ticks = ref.num_frames() - 1;
          if (opt.max_seconds > 0) ticks = std::min(ticks, static_cast<int>(std::floor(opt.max_seconds / dt + 1e-9)));
          w->scorer.reset(fs::path(motion_files[static_cast<std::size_t>(mi)]).stem().string(), ticks);
          const std::size_t row0 = sd.act.size() / static_cast<std::size_t>(na);
          int fall_tick = -1;
          if (w->executor && w->executor->reset(w->sim, ref) != Status::Ok) fall_tick = 0;
          for (int k = 0; k < ticks && fall_tick < 0; ++k) {
            const double t = k * dt;
            ref.sample(t + w->oracle.lookahead(), s_or);
            const Status st = w->oracle.act(w->sim.model(), w->sim.data(), s_or, w->targets.data());
            if (st != Status::Ok)
              throw Error(st, "oracle failed on " + motion_files[static_cast<std::size_t>(mi)] + " at tick " +
                                  std::to_string(k) + ": " + status_name(st));
            ref.sample(t + dt, s_goal);
            const Status s3 = w->b3.build(w->sim.state(), s_goal, r3.data());
            const Status sf = w->bf.build(w->sim.state(), s_goal, rf.data());
            if (s3 != Status::Ok || sf != Status::Ok) {  // a blown-up state: end the episode as a fall
              fall_tick = k;
              break;
            }
            if (w->executor && w->executor->act(w->sim, ref, k, w->learned) != Status::Ok) {
              fall_tick = k;  // a non-finite network output: the learned policy failed here
              break;
            }
            if (opt.effective_obs_noise() > 0) {
              w->n3.apply(r3.data(), w->sim.obs_noise_rng());
              w->nf.apply(rf.data(), w->sim.obs_noise_rng());
            }
            sd.o3.insert(sd.o3.end(), r3.begin(), r3.end());
            sd.of.insert(sd.of.end(), rf.begin(), rf.end());
            for (int j = 0; j < na; ++j) {
              sd.act.push_back(static_cast<float>(w->targets[j]));
              double& n = w->noise[j];
              n = ou_a * n + ou_b * sigma * act_rng.normal();
              const double a = w->executor ? w->targets[j] + opt.executor_mix * (w->learned[j] - w->targets[j]) : w->targets[j];
              w->executed[j] = std::min(w->upper[j], std::max(w->lower[j], a + n));
              sd.exe.push_back(static_cast<float>(w->executed[j]));
            }
            w->sim.set_targets(w->executed);
            w->sim.step();
            if (!w->scorer.add_frame(w->sim.body_positions(), s_goal.body_pos)) {
              fall_tick = k;
              break;
            }
          }
          long kept = static_cast<long>(sd.act.size() / static_cast<std::size_t>(na) - row0);
          bool dropped = false;
          if (fall_tick >= 0) {
            ++sd.fallen;
            kept = std::max(0L, kept - fall_trim);
            if (opt.drop_fallen || kept < 25) {
              kept = 0;
              dropped = true;
              ++sd.dropped;
            }
            sd.o3.resize((row0 + static_cast<std::size_t>(kept)) * static_cast<std::size_t>(d3));
            sd.of.resize((row0 + static_cast<std::size_t>(kept)) * static_cast<std::size_t>(df));
            sd.act.resize((row0 + static_cast<std::size_t>(kept)) * static_cast<std::size_t>(na));
            sd.exe.resize(sd.act.size());
          }
          if (kept > 0) sd.ends.push_back(static_cast<int64_t>(row0) + kept);
          const DrSample& dr = w->sim.dr();
          sd.episodes.push_back({{"episode", e},
                                 {"motion", motion_names[static_cast<std::size_t>(mi)]},
                                 {"repeat", e / M},
                                 {"ticks", ticks},
                                 {"frames", kept},
                                 {"fell", fall_tick >= 0},
                                 {"fall_tick", fall_tick},
                                 {"dropped", dropped},
                                 {"action_noise_std", sigma},
                                 {"dr", dr_sample_json(dr)}});
          frames_done += kept;
          ++episodes_done;
        }
        // Write to a temporary folder, then rename: a shard on disk is always complete.
        const fs::path final_dir = fs::path(out_dir) / shard_name(s);
        const fs::path tmp = fs::path(out_dir) / (shard_name(s) + ".tmp");
        fs::remove_all(tmp);
        fs::create_directories(tmp);
        const long N = static_cast<long>(sd.act.size() / static_cast<std::size_t>(na));
        write_npy((tmp / "obs_3point.npy").string(), "<f4", {N, d3}, sd.o3.data(), sd.o3.size() * sizeof(float));
        write_npy((tmp / "obs_full.npy").string(), "<f4", {N, df}, sd.of.data(), sd.of.size() * sizeof(float));
        write_npy((tmp / "action.npy").string(), "<f4", {N, na}, sd.act.data(), sd.act.size() * sizeof(float));
        write_npy((tmp / "executed_action.npy").string(), "<f4", {N, na}, sd.exe.data(), sd.exe.size() * sizeof(float));
        write_npy((tmp / "episode_ends.npy").string(), "<i8", {static_cast<long>(sd.ends.size())}, sd.ends.data(),
                  sd.ends.size() * sizeof(int64_t));
        {
          std::ofstream f(tmp / "episodes.json");
          f << json{{"shard", shard_name(s)},
                    {"frames", N},
                    {"episodes_kept", static_cast<long>(sd.ends.size())},
                    {"fallen", sd.fallen},
                    {"dropped", sd.dropped},
                    {"episodes", sd.episodes}}
                   .dump(1)
            << "\n";
          if (!f) throw Error(Status::IO, "cannot write " + (tmp / "episodes.json").string());
        }
        fs::remove_all(final_dir);
        fs::rename(tmp, final_dir);
        std::lock_guard<std::mutex> lk(mu);
        ShardInfo& info = res.shards[static_cast<std::size_t>(s)];
        info.frames = N;
        info.episodes = static_cast<long>(sd.ends.size());
        info.fallen = sd.fallen;
        res.dropped += sd.dropped;
      }
    } catch (...) {
      std::lock_guard<std::mutex> lk(mu);
      if (!error) error = std::current_exception();
      next_shard = S;  // stop the others at their next shard
    }
  };

  std::vector<std::thread> threads;
  for (int j = 0; j < opt.jobs; ++j) threads.emplace_back(work);
  std::atomic<bool> finished{false};
  std::thread reporter([&]() {
    while (!finished) {
      if (progress) {
        CollectProgress p;
        p.episodes_done = episodes_done;
        p.episodes_total = E;
        p.frames = frames_done;
        p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        progress(p);
      }
      for (int i = 0; i < 5 && !finished; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  for (auto& t : threads) t.join();
  finished = true;
  reporter.join();
  if (error) std::rethrow_exception(error);

  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.frames_this_run = frames_done;
  res.frames_per_s = res.wall_s > 0 ? static_cast<double>(frames_done) / res.wall_s : 0.0;
  json shards = json::array();
  for (const auto& s : res.shards) {
    res.frames += s.frames;
    res.episodes += s.episodes;
    res.fallen += s.fallen;
    shards.push_back({{"name", s.name}, {"frames", s.frames}, {"episodes", s.episodes}});
  }
  if (progress) {
    CollectProgress p;
    p.episodes_done = E;
    p.episodes_total = E;
    p.frames = frames_done;
    p.elapsed_s = res.wall_s;
    progress(p);
  }
  const DrRanges& r = so.dr;
  const json manifest = {
      {"format", "hdc-dataset-v1"},
      {"complete", true},
      {"stage", collect_stage_name(opt.stage)},
      {"control_hz", static_cast<int>(std::lround(1.0 / dt))},
      {"action_dim", na},
      {"obs_dims", {{"3point", d3}, {"full", df}}},
      {"shards", shards},
      {"collect",
       {{"settings", settings},
        {"robot", model->spec().robot},
        {"scene", scene_path},
        {"dr_ranges",
         {{"enabled", r.enabled},
          {"friction", {r.friction_lo, r.friction_hi}},
          {"com_offset_m", r.com_offset},
          {"mass_scale", {r.mass_lo, r.mass_hi}},
          {"gain_scale", {r.gain_lo, r.gain_hi}},
          {"torque_noise", r.torque_noise},
          {"latency_s", {r.latency_lo_s, r.latency_hi_s}},
          {"push_interval_s", r.push_interval_s},
          {"push_max_vel", r.push_max_vel}}},
        {"jobs", opt.jobs},
        {"frames", res.frames},
        {"episodes_kept", res.episodes},
        {"episodes_fallen", res.fallen},
        {"shards_resumed", std::count_if(res.shards.begin(), res.shards.end(), [](const ShardInfo& s) { return s.resumed; })},
        {"frames_resumed", total_frames_resumed},
        {"frames_this_run", res.frames_this_run},
        {"wall_s", res.wall_s},
        {"frames_per_s", res.frames_per_s}}}};
  write_manifest(manifest);
  return res;
}

}  // namespace hdc::sim
