#include "tool_support.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <unistd.h>

#include "hdc/checked.h"
#include "hdc/data_path.h"
#include "hdc/error.h"
#include "hdc/input_file.h"
#include "hdc/json_intake.h"
#include "controller_policy.h"
#include "oracle_policy.h"
#include "track.h"

namespace hdc::sim {

cli::Option shared_option(const std::string& name) {
  static const std::vector<cli::Option> kShared = {
      {"policy", "SPEC", "FILE.safetensors or a shipped model's name (h1-full, h1-3point), oracle (the privileged expert), "
       "sensing_oracle (the oracle on an estimate from encoders and IMU; experimental) or reference_pd (PD on the reference)", "", true},
      {"env", "ENV", "clean, dr (domain randomization) or dr_noise (dr and observation noise)", "clean"},
      {"seed", "S", "seed of the episodes' randomization and sampling, an integer >= 0", "0"},
      {"max-seconds", "T", "score only the first T seconds of each motion, in [" + cli::num(kMinMaxSeconds) + ", " +
                               cli::num(kMaxMaxSeconds) + "]", "the whole motion"},
      {"json", "F", "also write the report as JSON to F (checked before the run)"},
      {"fps", "F", "frame rate of the motion CSV, in [1, 10000]", cli::num(kDefaultMotionFps)},
      {"obs-noise-level", "L", "with --env dr_noise: the paper's observation noise times L, in [0, 10]", "1"},
      {"obs-noise-terms", "T,...", "with --env dr_noise: noise only these of dof_pos, dof_vel, ang_vel, gravity, goal", "all"},
      {"policy-latency-ms", "MS", "tell a latency-term model MS, in [0, 1000], instead of each episode's true latency",
       "the true one"},
      {"sampling", "MODE", "stochastic or deterministic: how a model's controller samples", "the model's own"},
      {"oracle-reference", "REF", "conditioned or raw: the reference --policy oracle follows", "conditioned"},
      {"dr-terms", "TERMS", "with --env dr or dr_noise: all, latency (only) or no-latency (every DR term but it)", "all"},
  };
  for (const cli::Option& o : kShared)
    if (o.name == name) return o;
  throw Error(Status::Internal, "no shared option --" + name);
}

std::optional<double> max_seconds_arg(const Args& args) {
  if (!args.has("max-seconds")) return std::nullopt;
  return args.get_double_in("max-seconds", 0, kMinMaxSeconds, kMaxMaxSeconds);
}

int max_frames_for(std::optional<double> max_seconds, double control_dt) {
  if (!max_seconds) return 0;
  return checked_int<int>(std::floor(*max_seconds / control_dt + 1e-9) + 1, "--max-seconds frame count", 1,
                          std::numeric_limits<int>::max());
}

int max_frames_arg(const Args& args, double control_dt) { return max_frames_for(max_seconds_arg(args), control_dt); }

double obs_noise_level_arg(const Args& args, Env env) {
  if (!args.has("obs-noise-level")) return SimOptions::for_env(env, 0).obs_noise_level;
  if (env != Env::DrNoise) throw Error(Status::InvalidArgument, "--obs-noise-level needs --env dr_noise");
  return args.get_double_in("obs-noise-level", 0, 0, 10);
}

ObservationNoiseScales obs_noise_scales_arg(const Args& args, Env env) {
  const std::string terms = args.get_or("obs-noise-terms", "all");
  if (terms == "all") return {};
  if (env != Env::DrNoise) throw Error(Status::InvalidArgument, "--obs-noise-terms needs --env dr_noise");
  const ObservationNoiseScales paper;
  ObservationNoiseScales s{0, 0, 0, 0, 0};
  std::string known_names;
  for (const auto& [n, member] : kObservationNoiseTerms) known_names += (known_names.empty() ? "" : ", ") + std::string(n);
  size_t begin = 0;
  while (begin <= terms.size()) {
    const size_t end = std::min(terms.find(',', begin), terms.size());
    const std::string name = terms.substr(begin, end - begin);
    bool known = false;
    for (const auto& [n, member] : kObservationNoiseTerms)
      if (name == n) s.*member = paper.*member, known = true;
    if (!known)
      throw Error(Status::InvalidArgument, "--obs-noise-terms: unknown term '" + name +
                                               "' (expected all or a comma list of " + known_names + ")");
    begin = end + 1;
  }
  return s;
}

double policy_latency_arg(const Args& args) {
  if (!args.has("policy-latency-ms")) return -1.0;
  return args.get_double_in("policy-latency-ms", 0, 0, 1000) * 1e-3;
}

std::optional<hdc::Sampling> sampling_arg(const Args& args) {
  if (!args.has("sampling")) return std::nullopt;
  const std::string& s = args.get("sampling");
  for (const hdc::Sampling v : {hdc::Sampling::Stochastic, hdc::Sampling::Deterministic})
    if (s == hdc::sampling_name(v)) return v;
  throw Error(Status::InvalidArgument, "--sampling must be stochastic or deterministic, got '" + s + "'");
}

SimOptions sim_options_from_args(const Args& args) {
  const Env env = parse_env(args.get_or("env", "clean"));
  SimOptions o = SimOptions::for_env(env, args.get_u64("seed", 0));
  o.obs_noise_level = obs_noise_level_arg(args, env);
  o.obs_noise_scales = obs_noise_scales_arg(args, env);
  o.policy_latency_s = policy_latency_arg(args);
  o.policy_sampling = sampling_arg(args);
  const std::string oref = args.get_or("oracle-reference", "conditioned");
  if (oref != "conditioned" && oref != "raw")
    throw Error(Status::InvalidArgument, "--oracle-reference must be conditioned or raw, got '" + oref + "'");
  o.oracle_conditioning = oref == "conditioned";
  const std::string dr_terms = args.get_or("dr-terms", "all");
  if (dr_terms != "all" && env == Env::Clean) throw Error(Status::InvalidArgument, "--dr-terms needs --env dr or dr_noise");
  o.dr = o.dr.with_terms(dr_terms);
  return o;
}

ToolSetup make_tool_setup(const std::string& policy_spec, const std::vector<MotionFile>& motion_files,
                          const SimOptions& options) {
  ToolSetup t;
  t.robot = RobotModel::load(default_spec_path());
  t.motions = load_motions(motion_files, t.robot);
  t.sim_model = std::make_shared<const SimModel>(default_scene_path(), RobotConfig::from_spec(t.robot->spec()));
  t.options = options;
  t.sim = std::make_unique<Sim>(t.sim_model, t.options);
  t.policy = make_policy(policy_spec, {t.robot, t.sim_model, t.options}, t.motions.front());
  return t;
}

std::unique_ptr<SimPolicy> make_policy(const std::string& spec, const PolicyContext& ctx, const ReferenceMotion& shape_of) {
  // A bare name ("h1-full": no '/', no '.') is a shipped model, found by data_path.
  const bool is_name = spec != "oracle" && spec != "sensing_oracle" && spec != "reference_pd" && !spec.empty() &&
                       spec.find_first_of("/.") == std::string::npos;
  const bool is_file = is_name || (spec.size() > 12 && spec.compare(spec.size() - 12, 12, ".safetensors") == 0);
  if (!is_file && ctx.options.policy_sampling)
    throw Error(Status::InvalidArgument, "--sampling applies to a FILE.safetensors policy, not '" + spec + "'");
  if (spec == "oracle" || spec == "sensing_oracle") {
    OracleConfig c = oracle_config_for(*ctx.sim_model);
    c.condition_reference = ctx.options.oracle_conditioning;
    if (spec == "sensing_oracle") {
      // The filter is designed for the sensor noise of the episodes it runs (it also estimates
      // the disturbance the privileged oracle's observer measures).
      c.sensing = true;
      c.estimator.level = ctx.options.obs_noise_level;
      c.estimator.scales = ctx.options.obs_noise_scales;
    }
    return std::make_unique<OraclePolicy>(ctx.sim_model, shape_of, c);
  }
  if (!ctx.options.oracle_conditioning) throw Error(Status::InvalidArgument, "--oracle-reference applies to --policy oracle or sensing_oracle, not '" + spec + "'");
  if (spec == "reference_pd") return std::make_unique<ReferencePdPolicy>(shape_of);
  if (is_file) {
    ControllerPolicyOptions o;
    o.obs_noise_level = ctx.options.obs_noise_level;
    o.noise_scales = ctx.options.obs_noise_scales;
    o.seed = ctx.options.seed;
    o.told_latency_s = ctx.options.policy_latency_s;
    o.sampling = ctx.options.policy_sampling;
    return std::make_unique<ControllerPolicy>(is_name ? data_path("weights/" + spec + ".safetensors") : spec, ctx.robot,
                                              shape_of, o);
  }
  throw Error(Status::InvalidArgument,
              "unknown policy '" + spec + "' (expected oracle, reference_pd, FILE.safetensors or a shipped model's name)");
}

namespace {

// What a path that is not a regular file is, for messages (status follows links).
std::string entry_kind(const std::filesystem::path& p) {
  namespace fs = std::filesystem;
  std::error_code ec;
  switch (fs::status(p, ec).type()) {
    case fs::file_type::not_found: return "a broken link";
    case fs::file_type::directory: return "a directory";
    case fs::file_type::fifo: return "a FIFO";
    case fs::file_type::character: return "a character device";
    case fs::file_type::block: return "a block device";
    case fs::file_type::socket: return "a socket";
    default: return "not a regular file";
  }
}

std::string quoted_list(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size() && i < 3; ++i) out += (i ? ", '" : "'") + names[i] + "'";
  if (names.size() > 3) out += " and " + std::to_string(names.size() - 3) + " more";
  return out;
}

}  // namespace

MotionsManifest read_motions_manifest(const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_json_file(path, "motions manifest"));
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(Status::Format, path + ": " + e.what());
  }
  if (!j.is_object() || !j.contains("format") || j["format"] != "hdc-motions-v1")
    throw Error(Status::Format, path + ": not an hdc-motions-v1 manifest");
  MotionsManifest m;
  if (j.contains("complete")) {
    if (!j["complete"].is_boolean()) throw Error(Status::Format, path + ": \"complete\" is not true or false");
    m.complete = j["complete"].get<bool>();
  }
  if (!j.contains("motions") || !j["motions"].is_array()) throw Error(Status::Format, path + ": no \"motions\" list");
  // A frame rate: a number in [1, 10000] (read_motion_csv's range); `what` names its place.
  const auto fps_of = [&](const nlohmann::json& v, const std::string& what) {
    if (!v.is_number() || !(v.get<double>() >= 1 && v.get<double>() <= 10000))
      throw Error(Status::Format, path + ": " + what + " \"fps\" is not a number in [1, 10000] (got " + v.dump() + ")");
    return v.get<double>();
  };
  const double default_fps = j.contains("fps") ? fps_of(j["fps"], "the top-level") : kDefaultMotionFps;
  std::set<std::string> seen;
  for (const auto& e : j["motions"]) {
    if (!e.is_object() || !e.contains("file") || !e["file"].is_string())
      throw Error(Status::Format, path + ": a motion without a \"file\" name");
    const std::string f = e["file"].get<std::string>();
    if (f.size() < 5 || f.compare(f.size() - 4, 4, ".csv") != 0 || f.find('/') != std::string::npos ||
        f.find('\0') != std::string::npos || f[0] == '.')
      throw Error(Status::Format, path + ": motion file '" + f + "' is not a plain NAME.csv");
    if (!seen.insert(f).second) throw Error(Status::Format, path + ": motion file '" + f + "' listed twice");
    m.files.push_back(f);
    m.fps.push_back(e.contains("fps") ? fps_of(e["fps"], "motion '" + f + "':") : default_fps);
  }
  return m;
}

std::vector<std::string> list_motions(const std::string& dir) { return motion_paths(list_motion_files(dir)); }

std::vector<std::string> motion_paths(const std::vector<MotionFile>& files) {
  std::vector<std::string> out;
  out.reserve(files.size());
  for (const auto& f : files) out.push_back(f.path);
  return out;
}

std::vector<MotionFile> list_motion_files(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    if (fs::exists(fs::symlink_status(dir, ec)))
      throw Error(Status::IO, "motion folder '" + dir + "' is " + entry_kind(dir) + ", not a directory");
    throw Error(Status::IO, "motion folder '" + dir + "' does not exist");
  }
  std::vector<std::string> csv;  // file names
  bool has_manifest = false;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name == "manifest.json") has_manifest = true;
    if (e.path().extension() != ".csv") continue;
    std::error_code ec2;
    if (!fs::is_regular_file(e.path(), ec2))  // follows links: a FIFO, a directory, a broken link
      throw Error(Status::IO, "motion folder '" + dir + "': '" + name + "' is " + entry_kind(e.path()) +
                                  ", not a regular file");
    csv.push_back(name);
  }
  if (ec) throw Error(Status::IO, "cannot read motion folder '" + dir + "': " + ec.message());
  std::vector<std::string> names = csv;
  std::map<std::string, double> fps;  // by file name; absent: kDefaultMotionFps
  if (has_manifest) {
    // An hdc-motions folder: exactly the motions its manifest lists (a stale CSV is an error).
    const std::string mpath = (fs::path(dir) / "manifest.json").string();
    const MotionsManifest m = read_motions_manifest(mpath);
    if (!m.complete) throw Error(Status::Format, mpath + ": the hdc-motions run that writes it has not finished");
    const std::set<std::string> listed(m.files.begin(), m.files.end()), present(csv.begin(), csv.end());
    std::vector<std::string> unlisted, missing;
    for (const auto& n : csv)
      if (!listed.count(n)) unlisted.push_back(n);
    for (const auto& n : m.files)
      if (!present.count(n)) missing.push_back(n);
    std::sort(unlisted.begin(), unlisted.end());
    if (!unlisted.empty())
      throw Error(Status::Format, "motion folder '" + dir + "': " + quoted_list(unlisted) +
                                      " not listed in its manifest.json (stale or foreign files)");
    if (!missing.empty())
      throw Error(Status::IO, "motion folder '" + dir + "': " + quoted_list(missing) +
                                  " listed in its manifest.json but missing");
    names = m.files;
    for (std::size_t i = 0; i < m.files.size(); ++i) fps[m.files[i]] = m.fps[i];
  }
  if (names.empty()) throw Error(Status::IO, "motion folder '" + dir + "' has no .csv files");
  std::sort(names.begin(), names.end());
  std::vector<MotionFile> out;
  for (const auto& n : names) {
    const auto it = fps.find(n);
    out.push_back({(fs::path(dir) / n).string(), it == fps.end() ? kDefaultMotionFps : it->second});
  }
  return out;
}

void check_output_file(const std::string& path, const std::string& flag) {
  namespace fs = std::filesystem;
  if (path.empty()) throw Error(Status::InvalidArgument, flag + " needs a file name");
  std::error_code ec;
  const fs::path p(path);
  const fs::file_status st = fs::status(p, ec);
  if (fs::is_directory(st)) throw Error(Status::IO, flag + " '" + path + "' is a directory");
  const fs::path parent = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  if (!fs::is_directory(parent, ec))
    throw Error(Status::IO, flag + " '" + path + "': folder '" + parent.string() + "' does not exist");
  if (fs::exists(st)) {
    if (::access(path.c_str(), W_OK) != 0)
      throw Error(Status::IO, flag + " '" + path + "' is not writable: " + std::strerror(errno));
  } else if (::access(parent.c_str(), W_OK | X_OK) != 0) {
    throw Error(Status::IO, flag + " '" + path + "' cannot be created in '" + parent.string() + "': " +
                                std::strerror(errno));
  }
}

std::string motion_name(const std::string& path) { return std::filesystem::path(path).stem().string(); }

std::vector<ReferenceMotion> load_motions(const std::vector<MotionFile>& files, const std::shared_ptr<const RobotModel>& robot) {
  std::vector<ReferenceMotion> motions;
  motions.reserve(files.size());
  for (const auto& f : files) {
    motions.push_back(ReferenceMotion::load_csv(f.path, robot, f.fps));
    if (motions.back().num_frames() < 2)
      throw Error(Status::Format, "motion '" + f.path + "' is shorter than two control frames");
  }
  return motions;
}

double motion_fps_arg(const Args& args) { return args.get_double_in("fps", kDefaultMotionFps, 1, 10000); }

namespace {
// JSON has no NaN: metrics of an empty set are null.
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
}  // namespace

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(std::ceil(p * static_cast<double>(v.size()))) - (p > 0 ? 1 : 0));
  return v[i];
}

nlohmann::json report_json(const EvalReport& r) {
  const PooledMetrics p = pool(r.motions);
  nlohmann::json j;
  j["policy"] = r.policy;
  j["env"] = r.env;
  j["seed"] = r.seed;
  j["obs_noise_level"] = r.obs_noise_level;
  if (r.policy_latency_s >= 0) j["policy_latency_ms"] = r.policy_latency_s * 1e3;
  if (r.dr_terms != "all") j["dr_terms"] = r.dr_terms;
  if (r.obs_noise_terms != "all") j["obs_noise_terms"] = r.obs_noise_terms;
  j["sampling"] = r.sampling;
  j["motions"] = p.motions;
  j["success_rate"] = p.success_rate;
  j["mpjpe_g_mm"] = num(p.all.mpjpe_g_mm());
  j["mpjpe_mm"] = num(p.all.mpjpe_mm());
  j["acc_mm"] = num(p.all.acc_mm());
  j["vel_mm"] = num(p.all.vel_mm());
  j["succ"] = {{"motions", p.successes},
               {"mpjpe_g_mm", num(p.succ.mpjpe_g_mm())},
               {"mpjpe_mm", num(p.succ.mpjpe_mm())},
               {"acc_mm", num(p.succ.acc_mm())},
               {"vel_mm", num(p.succ.vel_mm())}};
  j["tick_ms_p50"] = num(1000.0 * median(r.tick_seconds));
  j["tick_ms_p99"] = num(1000.0 * percentile(r.tick_seconds, 0.99));
  j["ticks"] = r.tick_seconds.size();
  j["denoiser_calls_per_tick"] =
      r.tick_seconds.empty() ? 0.0 : static_cast<double>(r.denoiser_calls) / static_cast<double>(r.tick_seconds.size());
  nlohmann::json per = nlohmann::json::array();
  for (const auto& m : r.motions)
    per.push_back({{"name", m.name},
                   {"success", m.success},
                   {"frames", m.frames},
                   {"total_frames", m.total_frames},
                   {"fail_frame", m.fail_frame},
                   {"latency_ms", 1000.0 * SimOptions::kDt * m.dr.latency_steps},  // as applied
                   {"dr", dr_sample_json(m.dr)},
                   {"mpjpe_g_mm", num(m.sums.mpjpe_g_mm())},
                   {"mpjpe_mm", num(m.sums.mpjpe_mm())},
                   {"acc_mm", num(m.sums.acc_mm())},
                   {"vel_mm", num(m.sums.vel_mm())}});
  j["per_motion"] = per;
  return j;
}

std::string report_table(const EvalReport& r) {
  const PooledMetrics p = pool(r.motions);
  char line[512];
  std::ostringstream os;
  std::snprintf(line, sizeof line, "%-24s %-9s %7s %10s %9s %8s %8s %9s\n", "policy", "env", "Succ", "E_g-mpjpe",
                "E_mpjpe", "E_acc", "E_vel", "tick");
  os << line;
  std::string name = r.policy.size() > 24 ? "..." + r.policy.substr(r.policy.size() - 21) : r.policy;
  std::snprintf(line, sizeof line, "%-24s %-9s %6.1f%% %10.1f %9.1f %8.2f %8.2f %6.3f ms\n", name.c_str(), r.env.c_str(),
                100.0 * p.success_rate, p.all.mpjpe_g_mm(), p.all.mpjpe_mm(), p.all.acc_mm(), p.all.vel_mm(),
                1000.0 * median(r.tick_seconds));
  os << line;
  std::snprintf(line, sizeof line, "  (mm, mm/frame², mm/frame over all %d motions; successful %d: E_g-mpjpe %.1f, "
                "E_mpjpe %.1f, E_acc %.2f, E_vel %.2f)\n", p.motions, p.successes, p.succ.mpjpe_g_mm(),
                p.succ.mpjpe_mm(), p.succ.acc_mm(), p.succ.vel_mm());
  os << line;
  return os.str();
}

void write_json(const std::string& path, const nlohmann::json& j) {
  std::ofstream f(path);
  if (!f) throw Error(Status::IO, "cannot write JSON file '" + path + "'");
  f << j.dump(2) << "\n";
  if (!f) throw Error(Status::IO, "error writing JSON file '" + path + "'");
}

}  // namespace hdc::sim
