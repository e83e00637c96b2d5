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
#include "hdc/input_file.h"
#include "hdc/json_intake.h"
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

bool shard_complete(const fs::path& dir, ShardInfo& info) {
  const fs::path meta = dir / "episodes.json";
  if (!fs::exists(meta)) return false;
  try {
    const json j = json::parse(read_json_file(meta.string(), "shard metadata"));
    info.frames = j.at("frames").get<long>();
    info.episodes = j.at("episodes_kept").get<long>();
    info.fallen = j.at("fallen").get<long>();
    const auto h = read_npy_header((dir / "action.npy").string());
    const auto e = read_npy_header((dir / "episode_ends.npy").string());
    return h.shape.size() == 2 && h.shape[0] == info.frames && e.shape.size() == 1 && e.shape[0] == info.episodes &&
           fs::is_regular_file(dir / "obs_3point.npy") && fs::is_regular_file(dir / "obs_full.npy");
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
  // A regular file (never a FIFO); only the header is read: magic, version, length, <= 65535 bytes.
  const std::string head = read_input_file_head(path, "npy file", kMaxNpyFileBytes, 10 + 65535);
  const char* magic = head.data();
  if (head.size() < 10 || std::memcmp(magic, "\x93NUMPY", 6) != 0) throw Error(Status::Format, path + ": not an .npy file");
  if (magic[6] != 1 || magic[7] != 0)
    throw Error(Status::Format, path + ": npy version " + std::to_string(magic[6]) + "." + std::to_string(magic[7]) +
                                    " (expected 1.0)");
  const std::size_t len = static_cast<unsigned char>(magic[8]) | (static_cast<std::size_t>(static_cast<unsigned char>(magic[9])) << 8);
  if (head.size() < 10 + len) throw Error(Status::Format, path + ": truncated npy header");
  const std::string h = head.substr(10, len);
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

namespace {

// What every worker reads and nobody changes: the robot, the simulator settings, the motions and
// the episode plan (episode e runs motion e % M, its repeat e / M).
struct CollectPlan {
  const CollectOptions& opt;
  const std::vector<std::string>& motion_files;
  std::shared_ptr<const RobotModel> model;
  std::string scene_path;
  double dt = 0;
  std::vector<std::shared_ptr<const ReferenceMotion>> motions;
  long M = 0, E = 0, S = 0;  // motions, episodes, shards
  SimOptions so;
  std::shared_ptr<const SimModel> sim_model;
  json motion_names = json::array();
  std::shared_ptr<const Model> executor_model;  // loaded once, shared by the workers' controllers
  int fall_trim = 0;                            // ticks dropped before a fall
  int d3 = 0, df = 0, na = 0;                   // observation and action dims

  CollectPlan(const std::vector<std::string>& files, const CollectOptions& o) : opt(o), motion_files(files) {}
  long shard_begin(long s) const { return s * opt.episodes_per_shard; }
  long shard_end(long s) const { return std::min(E, shard_begin(s) + opt.episodes_per_shard); }
};

// Loads the robot and every motion (bad files fail before any simulation) and builds the
// simulator settings and model.
void plan_collection(CollectPlan& p) {
  const CollectOptions& opt = p.opt;
  const std::string spec_path = opt.spec_path.empty() ? default_spec_path() : opt.spec_path;
  p.scene_path = opt.scene_path.empty() ? default_scene_path() : opt.scene_path;
  p.model = RobotModel::load(spec_path);
  p.dt = p.model->spec().control_dt;
  if (!opt.motion_fps.empty() && opt.motion_fps.size() != p.motion_files.size())
    throw Error(Status::InvalidArgument, "collect: " + std::to_string(opt.motion_fps.size()) + " motion frame rates for " +
                                             std::to_string(p.motion_files.size()) + " motion files");
  for (std::size_t i = 0; i < p.motion_files.size(); ++i)
    p.motions.push_back(std::make_shared<const ReferenceMotion>(
        ReferenceMotion::load_csv(p.motion_files[i], p.model, opt.motion_fps.empty() ? 30.0 : opt.motion_fps[i])));

  p.M = static_cast<long>(p.motions.size());
  p.E = p.M * opt.repeats;
  if (opt.max_episodes > 0) p.E = std::min(p.E, static_cast<long>(opt.max_episodes));
  p.S = (p.E + opt.episodes_per_shard - 1) / opt.episodes_per_shard;

  SimOptions& so = p.so;
  so.seed = opt.seed;
  so.dr = opt.domain_randomization ? DrRanges::data() : DrRanges::none();
  if (!opt.pushes) so.dr.push_interval_s = 0.0;
  if (!opt.dr_range.empty()) so.dr = so.dr.with_ranges(opt.dr_range);
  so.dr.push_max_vel = opt.push_max_vel;
  so.obs_noise_level = 0;  // observation noise goes into the recorded observations, below
  auto sim_model = std::make_shared<const SimModel>(p.scene_path, RobotConfig::from_spec(p.model->spec()));
  if (std::abs(sim_model->model()->opt.timestep * so.decimation - p.dt) > 1e-9)
    throw Error(Status::InvalidArgument, "collect: scene timestep × decimation differs from the spec's control_dt");
  p.sim_model = std::move(sim_model);

  for (const auto& f : p.motion_files) p.motion_names.push_back(fs::path(f).filename().string());
  p.fall_trim = static_cast<int>(std::lround(opt.fall_trim_s / p.dt));
  p.d3 = ObservationLayout::make(p.model->num_joints(), p.model->num_bodies(BodySet::ThreePoint)).dim;
  p.df = ObservationLayout::make(p.model->num_joints(), p.model->num_bodies(BodySet::Full)).dim;
  p.na = p.model->num_joints();
}

// The settings a dataset is collected with (its manifest's collect.settings): a rerun resumes only
// with equal ones. Loads the executor here, so that a bad or mismatched file fails before
// anything is written.
json collect_settings(CollectPlan& p) {
  const CollectOptions& opt = p.opt;
  json settings = {{"stage", collect_stage_name(opt.stage)},
                   {"seed", opt.seed},
                   {"episodes_per_shard", opt.episodes_per_shard},
                   {"repeats", opt.repeats},
                   {"episodes", p.E},
                   {"max_seconds", opt.max_seconds},
                   {"action_noise_max_rad", opt.effective_action_noise()},
                   {"obs_noise_level", opt.effective_obs_noise()},
                   {"domain_randomization", opt.domain_randomization},
                   {"pushes", opt.pushes && opt.domain_randomization},
                   {"push_max_vel", opt.push_max_vel},
                   {"fall_trim_s", opt.fall_trim_s},
                   {"drop_fallen", opt.drop_fallen},
                   {"motions", p.motion_names}};
  // Only when used, so manifests of white-noise datasets stay resumable.
  if (opt.action_noise_tau > 0) settings["action_noise_tau_s"] = opt.action_noise_tau;
  if (!opt.dr_range.empty()) settings["dr_range"] = opt.dr_range;
  if (opt.sensing_oracle) settings["oracle"] = "sensing";
  if (!opt.executor.empty()) {
    p.executor_model = Model::load(opt.executor);
    (void)check_model_observation(*p.executor_model, opt.executor, p.model->spec());
    settings["executor"] = fs::path(opt.executor).filename().string();
    settings["executor_mix"] = opt.executor_mix;
  }
  return settings;
}

// Writes manifest.json through a temporary file, so that it is never half-written.
void write_manifest(const fs::path& out_dir, const json& m) {
  const fs::path tmp = out_dir / "manifest.json.tmp";
  {
    std::ofstream f(tmp);
    f << m.dump(1) << "\n";
    if (!f) throw Error(Status::IO, "cannot write " + tmp.string());
  }
  fs::rename(tmp, out_dir / "manifest.json");
}

// The shard index of "shard-NNNNN" or "shard-NNNNN.tmp" (what write_shard names), else -1.
long shard_index_of(const std::string& name) {
  std::string n = name;
  if (n.size() > 4 && n.compare(n.size() - 4, 4, ".tmp") == 0) n.resize(n.size() - 4);
  if (n.size() < 11 || n.size() > 18 || n.compare(0, 6, "shard-") != 0) return -1;
  for (std::size_t i = 6; i < n.size(); ++i)
    if (n[i] < '0' || n[i] > '9') return -1;
  return std::stol(n.substr(6));
}

std::string name_list(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size() && i < 3; ++i) out += (i ? ", '" : "'") + names[i] + "'";
  if (names.size() > 3) out += " and " + std::to_string(names.size() - 3) + " more";
  return out;
}

// Creates the output directory. A folder with anything but a collection's own entries
// (manifest.json, shard-NNNNN of the plan, their .tmp) is refused, naming them, as is one with
// shards but no manifest; one whose manifest holds other settings is refused unless overwrite,
// which removes the collection's own entries first (so does overwrite with equal settings: a
// fresh run, not a resume). Records the settings before the first shard in a new one, so that an
// interrupted run resumes only with the same settings.
void open_output(const std::string& out_dir, const json& settings, CollectStage stage, long num_shards,
                 bool overwrite) {
  const fs::path dir(out_dir);
  const fs::path manifest_path = dir / "manifest.json";
  std::error_code ec;
  if (fs::exists(fs::symlink_status(dir, ec)) && !fs::is_directory(dir, ec))
    throw Error(Status::IO, "collect: output '" + out_dir + "' exists and is not a directory");
  std::vector<std::string> foreign, beyond, own;
  if (fs::is_directory(dir, ec)) {
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string name = e.path().filename().string();
      const long s = shard_index_of(name);
      if (name == "manifest.json" || name == "manifest.json.tmp" || s >= 0)
        own.push_back(name);
      else
        foreign.push_back(name);
      if (s >= num_shards) beyond.push_back(name);
    }
    if (ec) throw Error(Status::IO, "collect: cannot list output folder '" + out_dir + "': " + ec.message());
  }
  std::sort(foreign.begin(), foreign.end());
  std::sort(beyond.begin(), beyond.end());
  if (!foreign.empty())
    throw Error(Status::InvalidArgument, "collect: output folder " + out_dir + " holds " + name_list(foreign) +
                                             ", not written by a collection; use an empty or new --out");
  const bool has_manifest = fs::exists(fs::symlink_status(manifest_path, ec));
  if (!own.empty() && !has_manifest)
    throw Error(Status::InvalidArgument, "collect: output folder " + out_dir + " holds " + name_list(own) +
                                             " but no manifest.json; use an empty or new --out");
  if (has_manifest) {
    json old;
    try {
      old = json::parse(read_json_file(manifest_path.string(), "dataset manifest"));
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      throw Error(Status::Format, manifest_path.string() + ": " + e.what());
    }
    if (!old.is_object() || old.value("format", json()) != "hdc-dataset-v1")
      throw Error(Status::InvalidArgument, "collect: " + manifest_path.string() +
                                               " is not an hdc-dataset-v1 manifest; use an empty or new --out");
    const bool same = old.contains("collect") && old["collect"].contains("settings") && old["collect"]["settings"] == settings;
    if (overwrite) {
      for (const auto& name : own) fs::remove_all(dir / name);
    } else if (!same) {
      throw Error(Status::InvalidArgument, "collect: " + out_dir +
                                               " holds a dataset collected with other settings; use another --out "
                                               "(or --overwrite to replace it)");
    } else if (!beyond.empty()) {
      throw Error(Status::InvalidArgument, "collect: " + out_dir + " holds " + name_list(beyond) +
                                               ", beyond the " + std::to_string(num_shards) +
                                               " shards its manifest's settings make; use --overwrite or another --out");
    }
  }
  fs::create_directories(out_dir);
  if (!fs::exists(manifest_path))
    write_manifest(out_dir, {{"format", "hdc-dataset-v1"}, {"complete", false}, {"stage", collect_stage_name(stage)},
                             {"shards", json::array()}, {"collect", {{"settings", settings}}}});
}

// The shards of a previous run found complete on disk; the others are to do.
struct ShardPlan {
  std::vector<char> pending;
  long frames_resumed = 0, episodes_resumed = 0;
};

ShardPlan find_finished_shards(const CollectPlan& p, const std::string& out_dir, std::vector<ShardInfo>& shards) {
  ShardPlan plan;
  shards.resize(static_cast<std::size_t>(p.S));
  plan.pending.assign(static_cast<std::size_t>(p.S), 1);
  for (long s = 0; s < p.S; ++s) {
    ShardInfo& info = shards[static_cast<std::size_t>(s)];
    info.name = shard_name(s);
    if (shard_complete(fs::path(out_dir) / info.name, info)) {
      info.resumed = true;
      plan.pending[static_cast<std::size_t>(s)] = 0;
      plan.frames_resumed += info.frames;
      plan.episodes_resumed += p.shard_end(s) - p.shard_begin(s);
    }
  }
  return plan;
}

// One shard's rows and episode records, as the worker collects them.
struct ShardData {
  std::vector<float> o3, of, act, exe;  // exe: the targets sent to the robot (label + action noise)
  std::vector<int64_t> ends;
  json episodes = json::array();
  long fallen = 0, dropped = 0;
  long rows(int na) const { return static_cast<long>(act.size() / static_cast<std::size_t>(na)); }
};

// Writes a shard to a temporary folder, then renames it: a shard on disk is always complete.
void write_shard(const std::string& out_dir, long s, const ShardData& sd, int d3, int df, int na) {
  const fs::path final_dir = fs::path(out_dir) / shard_name(s);
  const fs::path tmp = fs::path(out_dir) / (shard_name(s) + ".tmp");
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  const long N = sd.rows(na);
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
}

// One thread's collector: its simulator, expert, observation builders and (optionally)
// executor. collect_shard runs a shard's episodes, each an oracle rollout recorded tick by tick.
class CollectWorker {
 public:
  CollectWorker(const CollectPlan& plan, std::atomic<long>& frames_done, std::atomic<long>& episodes_done)
      : p_(plan),
        opt_(plan.opt),
        frames_done_(frames_done),
        episodes_done_(episodes_done),
        sim_(plan.sim_model, plan.so),
        oracle_(plan.sim_model->model(), collect_oracle_config(plan)),
        conditioner_(plan.model->spec(), plan.sim_model->model(), oracle_.config().conditioner),
        b3_(plan.model, BodySet::ThreePoint),
        bf_(plan.model, BodySet::Full),
        n3_(b3_.layout(), recorded_noise_scales(plan.opt), std::max(0.0, plan.opt.effective_obs_noise())),
        nf_(bf_.layout(), recorded_noise_scales(plan.opt), std::max(0.0, plan.opt.effective_obs_noise())),
        reading_(plan.model->num_joints()),
        scorer_(plan.model->num_bodies(BodySet::Full)) {
    const auto& m = plan.model;
    const int nj = m->num_joints();
    if (plan.executor_model)
      executor_ = make_executor(plan.executor_model, opt_.executor, m, *plan.motions[0], opt_.effective_obs_noise(),
                                opt_.seed);
    targets_.resize(nj);
    executed_.resize(nj);
    learned_.setZero(nj);
    noise_.setZero(nj);
    lower_.resize(nj);
    upper_.resize(nj);
    for (int j = 0; j < nj; ++j) {
      lower_[j] = m->spec().joints[static_cast<std::size_t>(j)].lower;
      upper_[j] = m->spec().joints[static_cast<std::size_t>(j)].upper;
    }
  }

  // The episodes of shard s, recorded.
  ShardData collect_shard(long s) {
    ShardData sd;
    s_or_ = p_.motions[0]->make_sample();
    s_goal_ = p_.motions[0]->make_sample();
    r3_.assign(static_cast<std::size_t>(p_.d3), 0.0f);
    rf_.assign(static_cast<std::size_t>(p_.df), 0.0f);
    for (long e = p_.shard_begin(s); e < p_.shard_end(s); ++e) run_episode(e, sd);
    return sd;
  }

 private:
  // Episode e: reset to the motion's first frame with the episode's DR sample, roll out until the
  // motion ends or the robot fails, keep (or drop) the rows and record the episode.
  void run_episode(long e, ShardData& sd) {
    const long mi = e % p_.M;
    const ReferenceMotion& ref = *p_.motions[static_cast<std::size_t>(mi)];
    const MotionSample& f0 = ref.frame(0);
    const bool started_at_reference = sim_.reset_to_reference(f0, static_cast<uint64_t>(e));
    oracle_.reset(sim_.data(), sim_.dr().latency_steps);
    // The oracle tracks the conditioned reference; observations, goals and scores stay the raw one.
    const ReferenceMotion& tracked = oracle_.config().condition_reference ? conditioner_.condition(ref, sim_.data()) : ref;
    const ConditionerReport cr = oracle_.config().condition_reference ? conditioner_.report() : ConditionerReport{};
    Rng act_rng(stream_seed(opt_.seed, static_cast<uint64_t>(e), 3));
    const double sigma = act_rng.uniform(0.0, opt_.effective_action_noise());
    // OU step n <- a n + b σ ξ; a = 0, b = 1 is white noise. Starts from its stationary law.
    const double ou_a = opt_.action_noise_tau > 0 ? std::exp(-p_.dt / opt_.action_noise_tau) : 0.0;
    const double ou_b = std::sqrt(1.0 - ou_a * ou_a);
    for (int j = 0; j < p_.na; ++j) noise_[j] = ou_a > 0 ? sigma * act_rng.normal() : 0.0;
    int ticks = ref.num_frames() - 1;
    if (opt_.max_seconds > 0) ticks = std::min(ticks, static_cast<int>(std::floor(opt_.max_seconds / p_.dt + 1e-9)));
    scorer_.reset(fs::path(p_.motion_files[static_cast<std::size_t>(mi)]).stem().string(), ticks);
    const std::size_t row0 = static_cast<std::size_t>(sd.rows(p_.na));
    int fall_tick = -1;
    if (executor_) {
      executor_->bind(sim_, ref);
      if (executor_->reset(sim_.state()) != Status::Ok) fall_tick = 0;
    }
    for (int k = 0; k < ticks && fall_tick < 0; ++k)
      if (!tick(ref, tracked, mi, k, act_rng, sigma, ou_a, ou_b, sd)) fall_tick = k;

    const Kept kept = keep_rows(sd, row0, fall_tick);
    const DrSample& dr = sim_.dr();
    sd.episodes.push_back({{"episode", e},
                           {"motion", p_.motion_names[static_cast<std::size_t>(mi)]},
                           {"repeat", e / p_.M},
                           {"ticks", ticks},
                           {"frames", kept.rows},
                           {"fell", fall_tick >= 0},
                           {"fall_tick", fall_tick},
                           {"dropped", kept.dropped},
                           {"action_noise_std", sigma},
                           {"started_at_reference", started_at_reference},
                           {"conditioner",
                            {{"pass_through", cr.pass_through},
                             {"raw_foot_slide_m", cr.raw_foot_slide_m},
                             {"raw_foot_lift_m", cr.raw_foot_lift_m},
                             {"raw_limit_overshoot_rad", cr.raw_limit_overshoot_rad}}},
                           {"dr", dr_sample_json(dr)}});
    frames_done_ += kept.rows;
    ++episodes_done_;
  }

  // Control tick k: the oracle's label, the observations of the state and the goal, the executed
  // (noised, optionally learned) targets, one simulator step. False when the robot failed here.
  bool tick(const ReferenceMotion& ref, const ReferenceMotion& tracked, long mi, int k, Rng& act_rng, double sigma,
            double ou_a, double ou_b, ShardData& sd) {
    const double t = k * p_.dt;
    tracked.sample(t + oracle_.lookahead(), s_or_);
    if (opt_.sensing_oracle) {
      reading_.read(sim_.state());
      sensor_noise_.apply(reading_, sim_.obs_noise_rng());
    }
    const Status st = opt_.sensing_oracle ? oracle_.act(reading_, s_or_, targets_.data())
                                          : oracle_.act(sim_.model(), sim_.data(), s_or_, targets_.data());
    if (st != Status::Ok)
      throw Error(st, "oracle failed on " + p_.motion_files[static_cast<std::size_t>(mi)] + " at tick " +
                          std::to_string(k) + ": " + status_name(st));
    ref.sample(t + p_.dt, s_goal_);
    const Status s3 = b3_.build(sim_.state(), s_goal_, r3_.data());
    const Status sf = bf_.build(sim_.state(), s_goal_, rf_.data());
    if (s3 != Status::Ok || sf != Status::Ok) return false;  // a blown-up state: end the episode as a fall
    // A non-finite network output: the learned policy failed here.
    if (executor_ && executor_->act(sim_.state(), t, learned_) != Status::Ok) return false;
    if (opt_.sensing_oracle) {  // the state terms are what the oracle sensed
      record_reading(b3_.layout(), r3_.data());
      record_reading(bf_.layout(), rf_.data());
    }
    if (opt_.effective_obs_noise() > 0) {
      n3_.apply(r3_.data(), sim_.obs_noise_rng());
      nf_.apply(rf_.data(), sim_.obs_noise_rng());
    }
    sd.o3.insert(sd.o3.end(), r3_.begin(), r3_.end());
    sd.of.insert(sd.of.end(), rf_.begin(), rf_.end());
    for (int j = 0; j < p_.na; ++j) {
      sd.act.push_back(static_cast<float>(targets_[j]));
      double& n = noise_[j];
      n = ou_a * n + ou_b * sigma * act_rng.normal();
      const double a = executor_ ? targets_[j] + opt_.executor_mix * (learned_[j] - targets_[j]) : targets_[j];
      executed_[j] = std::min(upper_[j], std::max(lower_[j], a + n));
      sd.exe.push_back(static_cast<float>(executed_[j]));
    }
    sim_.set_targets(executed_);
    sim_.step();
    return scorer_.add_frame(sim_.body_positions(), s_goal_.body_pos);
  }

  struct Kept {
    long rows = 0;
    bool dropped = false;
  };
  // The rows of the episode that began at row0 that stay: all of a finished one; of a fallen one
  // all but the last fall_trim, none if that leaves fewer than 25 or with drop_fallen.
  Kept keep_rows(ShardData& sd, std::size_t row0, int fall_tick) const {
    Kept kept;
    kept.rows = static_cast<long>(sd.rows(p_.na) - static_cast<long>(row0));
    if (fall_tick >= 0) {
      ++sd.fallen;
      kept.rows = std::max(0L, kept.rows - p_.fall_trim);
      if (opt_.drop_fallen || kept.rows < 25) {
        kept.rows = 0;
        kept.dropped = true;
        ++sd.dropped;
      }
      const std::size_t end = row0 + static_cast<std::size_t>(kept.rows);
      sd.o3.resize(end * static_cast<std::size_t>(p_.d3));
      sd.of.resize(end * static_cast<std::size_t>(p_.df));
      sd.act.resize(end * static_cast<std::size_t>(p_.na));
      sd.exe.resize(sd.act.size());
    }
    if (kept.rows > 0) sd.ends.push_back(static_cast<int64_t>(row0) + kept.rows);
    return kept;
  }

  const CollectPlan& p_;
  const CollectOptions& opt_;
  std::atomic<long>& frames_done_;
  std::atomic<long>& episodes_done_;
  Sim sim_;
  // The oracle of the collection: privileged, or sensing with its filter designed for the
  // stage's noise.
  static OracleConfig collect_oracle_config(const CollectPlan& plan) {
    OracleConfig c = oracle_config_for(*plan.sim_model);
    c.sensing = plan.opt.sensing_oracle;
    c.estimator.level = std::max(0.0, plan.opt.effective_obs_noise());
    return c;
  }
  // With the sensing oracle the sensors' noise is already in its readings: the recorded
  // observations add only the goal's.
  static ObservationNoiseScales recorded_noise_scales(const CollectOptions& opt) {
    ObservationNoiseScales s;
    if (opt.sensing_oracle) s.dof_pos = s.dof_vel = s.ang_vel = s.gravity = 0;
    return s;
  }
  // The reading in an observation's state terms (the layout's q, q̇, gyro, gravity).
  void record_reading(const ObservationLayout& l, float* obs) const noexcept {
    for (int j = 0; j < l.num_joints; ++j) {
      obs[l.dof_pos + j] = static_cast<float>(reading_.q[j]);
      obs[l.dof_vel + j] = static_cast<float>(reading_.qd[j]);
    }
    for (int k = 0; k < 3; ++k) {
      obs[l.ang_vel + k] = static_cast<float>(reading_.gyro[k]);
      obs[l.gravity + k] = static_cast<float>(reading_.gravity[k]);
    }
  }

  Oracle oracle_;
  ReferenceConditioner conditioner_;
  ObservationBuilder b3_, bf_;
  ObservationNoise n3_, nf_;
  SensorReading reading_;  // the sensing oracle's readings, noised by sensor_noise_
  SensorNoise sensor_noise_{ObservationNoiseScales{}, std::max(0.0, p_.opt.effective_obs_noise())};
  MotionScorer scorer_;
  std::unique_ptr<ControllerPolicy> executor_;  // null: the oracle's action is executed
  Eigen::VectorXd targets_, executed_, learned_, lower_, upper_, noise_;
  MotionSample s_or_, s_goal_;  // the oracle's (look-ahead) reference, the observation's goal
  std::vector<float> r3_, rf_;  // one tick's observations
};

// Runs opt.jobs threads over the shards to do, each with its own worker (made at its first shard),
// and a reporter calling `progress` about twice a second. The first error stops the others at
// their next shard and is rethrown here.
void run_workers(const CollectPlan& p, const std::string& out_dir, const ShardPlan& plan, CollectResult& res,
                 std::atomic<long>& frames_done, std::atomic<long>& episodes_done,
                 std::chrono::steady_clock::time_point t0, const std::function<void(const CollectProgress&)>& progress) {
  std::atomic<long> next_shard{0};
  std::mutex mu;
  std::exception_ptr error;
  auto work = [&]() {
    try {
      std::unique_ptr<CollectWorker> w;
      for (long s; (s = next_shard++) < p.S;) {
        if (!plan.pending[static_cast<std::size_t>(s)]) continue;
        if (!w) w = std::make_unique<CollectWorker>(p, frames_done, episodes_done);
        const ShardData sd = w->collect_shard(s);
        write_shard(out_dir, s, sd, p.d3, p.df, p.na);
        std::lock_guard<std::mutex> lk(mu);
        ShardInfo& info = res.shards[static_cast<std::size_t>(s)];
        info.frames = sd.rows(p.na);
        info.episodes = static_cast<long>(sd.ends.size());
        info.fallen = sd.fallen;
        res.dropped += sd.dropped;
      }
    } catch (...) {
      std::lock_guard<std::mutex> lk(mu);
      if (!error) error = std::current_exception();
      next_shard = p.S;  // stop the others at their next shard
    }
  };

  std::vector<std::thread> threads;
  for (int j = 0; j < p.opt.jobs; ++j) threads.emplace_back(work);
  std::atomic<bool> finished{false};
  std::thread reporter([&]() {
    while (!finished) {
      if (progress) {
        CollectProgress pr;
        pr.episodes_done = episodes_done;
        pr.episodes_total = p.E;
        pr.frames = frames_done;
        pr.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        progress(pr);
      }
      for (int i = 0; i < 5 && !finished; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  for (auto& t : threads) t.join();
  finished = true;
  reporter.join();
  if (error) std::rethrow_exception(error);
}

// The finished dataset's manifest.
json final_manifest(const CollectPlan& p, const json& settings, const CollectResult& res, const json& shards,
                    long frames_resumed) {
  const DrRanges& r = p.so.dr;
  return {{"format", "hdc-dataset-v1"},
          {"complete", true},
          {"stage", collect_stage_name(p.opt.stage)},
          {"control_hz", static_cast<int>(std::lround(1.0 / p.dt))},
          {"action_dim", p.na},
          {"obs_dims", {{"3point", p.d3}, {"full", p.df}}},
          {"shards", shards},
          {"collect",
           {{"settings", settings},
            {"robot", p.model->spec().robot},
            {"scene", p.scene_path},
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
            {"jobs", p.opt.jobs},
            {"frames", res.frames},
            {"episodes_kept", res.episodes},
            {"episodes_fallen", res.fallen},
            {"shards_resumed",
             std::count_if(res.shards.begin(), res.shards.end(), [](const ShardInfo& s) { return s.resumed; })},
            {"frames_resumed", frames_resumed},
            {"frames_this_run", res.frames_this_run},
            {"wall_s", res.wall_s},
            {"frames_per_s", res.frames_per_s}}}};
}

}  // namespace

CollectResult collect_dataset(const std::vector<std::string>& motion_files, const std::string& out_dir,
                              const CollectOptions& opt, const std::function<void(const CollectProgress&)>& progress) {
  opt.validate();
  if (motion_files.empty()) throw Error(Status::InvalidArgument, "collect: no motion files");
  CollectPlan p(motion_files, opt);
  plan_collection(p);
  const json settings = collect_settings(p);
  open_output(out_dir, settings, opt.stage, p.S, opt.overwrite);

  CollectResult res;
  const ShardPlan plan = find_finished_shards(p, out_dir, res.shards);
  std::atomic<long> frames_done{0}, episodes_done{plan.episodes_resumed};
  const auto t0 = std::chrono::steady_clock::now();
  run_workers(p, out_dir, plan, res, frames_done, episodes_done, t0, progress);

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
  if (progress) progress({p.E, p.E, frames_done, res.wall_s});
  write_manifest(out_dir, final_manifest(p, settings, res, shards, plan.frames_resumed));
  return res;
}

}  // namespace hdc::sim
