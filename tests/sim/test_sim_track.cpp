// Tracking loop, weights-file policy (hdc::Controller + ObservationBuilder) and the tools'
// handling of bad input.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "controller_policy.h"
#include "hdc/error.h"
#include "hdc/safetensors.h"
#include "run_tool.h"
#include "sim_fixture.h"
#include "tool_support.h"
#include "track.h"

using namespace hdc::sim;
using hdc_test::robot;
using hdc_test::sim_model;
using hdc_test::run_tool;
namespace fs = std::filesystem;

namespace {

// Home pose with waving arms, pelvis still, 30 fps.
hdc::MotionClip wave_clip(double seconds) {
  hdc::MotionClip c;
  const int n = static_cast<int>(seconds * 30) + 1;
  c.q.resize(19, n);
  const Eigen::VectorXd home = robot()->spec().home_q();
  for (int i = 0; i < n; ++i) {
    const double t = i / 30.0;
    c.root_pos.emplace_back(0, 0, 0.98);
    c.root_quat.emplace_back(1, 0, 0, 0);
    Eigen::VectorXd q = home;
    q[11] = -0.5 * std::sin(M_PI * t);
    q[15] = 0.5 * std::sin(M_PI * t);
    q[14] = q[18] = 0.8;
    c.q.col(i) = q;
  }
  return c;
}

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / ("hdc_sim_track_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// A tiny random model with the design.md tensor names and an observation section for the H1.
// latency: the model's "observation.latency" (a JSON value, null = absent); true adds one obs value.
// kind: "hdc" (the streaming DiT), "ddpm" / "ddim" (the same DiT, full-sequence sampling) or "mlp"
// (design.md "Baselines").
std::string write_tiny_model(const std::string& path, const std::string& goal, const std::string& robot_name = "unitree_h1",
                             const nlohmann::json& latency = nullptr, const std::string& kind = "hdc") {
  const int d = 16, ffn = 32, to = 2, ta = 2, ad = 19;
  const auto& spec = robot()->spec();
  const int J = goal == "3point" ? 3 : 23;
  const int od = 44 + 9 * J + (latency == true ? 1 : 0);
  hdc::Rng rng(5);
  std::map<std::string, hdc::Tensor> t;
  const auto add = [&](const std::string& name, std::vector<int64_t> shape, double scale, double offset = 0) {
    hdc::Tensor x;
    x.shape = shape;
    int64_t n = 1;
    for (auto s : shape) n *= s;
    for (int64_t i = 0; i < n; ++i) x.data.push_back(static_cast<float>(offset + scale * rng.uniform(-1, 1)));
    t[name] = x;
  };
  const auto attn = [&](const std::string& p) {
    add(p + ".in_proj_weight", {3 * d, d}, 0.2);
    add(p + ".in_proj_bias", {3 * d}, 0.01);
    add(p + ".out_proj.weight", {d, d}, 0.2);
    add(p + ".out_proj.bias", {d}, 0.01);
  };
  const auto ff_norms = [&](const std::string& p, int norms) {
    add(p + ".linear1.weight", {ffn, d}, 0.2);
    add(p + ".linear1.bias", {ffn}, 0.01);
    add(p + ".linear2.weight", {d, ffn}, 0.2);
    add(p + ".linear2.bias", {d}, 0.01);
    for (int i = 1; i <= norms; ++i) {
      add(p + ".norm" + std::to_string(i) + ".weight", {d}, 0.0, 1.0);
      add(p + ".norm" + std::to_string(i) + ".bias", {d}, 0.0);
    }
  };
  if (kind == "mlp") {  // [T_o·obs_dim] -> 2 hidden layers of d -> action_dim
    add("layers.0.weight", {d, to * od}, 0.1);
    add("layers.0.bias", {d}, 0.01);
    add("layers.1.weight", {d, d}, 0.2);
    add("layers.1.bias", {d}, 0.01);
    add("layers.2.weight", {ad, d}, 0.1);
    add("layers.2.bias", {ad}, 0.01);
  } else {
  add("obs_emb.weight", {d, od}, 0.1);
  add("obs_emb.bias", {d}, 0.01);
  add("obs_pos_emb", {to, d}, 0.1);
  add("enc_norm.weight", {d}, 0.0, 1.0);
  add("enc_norm.bias", {d}, 0.0);
  attn("encoder.layers.0.self_attn");
  ff_norms("encoder.layers.0", 2);
  add("act_emb.weight", {d, ad}, 0.1);
  add("act_emb.bias", {d}, 0.01);
  add("act_pos_emb", {ta, d}, 0.1);
  add("time_mlp.0.weight", {4 * d, d}, 0.1);
  add("time_mlp.0.bias", {4 * d}, 0.01);
  add("time_mlp.2.weight", {d, 4 * d}, 0.1);
  add("time_mlp.2.bias", {d}, 0.01);
  attn("decoder.layers.0.self_attn");
  attn("decoder.layers.0.multihead_attn");
  ff_norms("decoder.layers.0", 3);
  add("ln_f.weight", {d}, 0.0, 1.0);
  add("ln_f.bias", {d}, 0.0);
  add("head.weight", {ad, d}, 0.1);
  add("head.bias", {ad}, 0.01);
  }
  add("norm.obs_mean", {od}, 0.0);
  add("norm.obs_std", {od}, 0.0, 1.0);
  add("norm.act_std", {ad}, 0.0, 0.02);
  hdc::Tensor mean;  // actions around the home pose
  mean.shape = {ad};
  for (int j = 0; j < ad; ++j) mean.data.push_back(static_cast<float>(spec.joints[static_cast<size_t>(j)].home));
  t["norm.act_mean"] = mean;

  nlohmann::json obs = {{"goal", goal}, {"imu_body", "torso_link"}};
  for (const auto& j : spec.joints) obs["joints"].push_back(j.name);
  obs["bodies"] = goal == "3point" ? spec.three_point : spec.full;
  if (!latency.is_null()) obs["latency"] = latency;
  nlohmann::json cfg = {
      {"model", {{"obs_dim", od}, {"action_dim", ad}, {"obs_horizon", to}, {"action_horizon", ta}, {"d_model", d},
                 {"n_heads", 2}, {"n_enc_layers", 1}, {"n_dec_layers", 1}, {"ffn_dim", ffn}, {"prediction", "x0"}}},
      {"schedule", {{"num_levels", 4}, {"beta_schedule", "squaredcos_cap_v2"}, {"beta_start", 0.0001},
                    {"beta_end", 0.02}, {"clip_sample", 0.0}}},
      {"inference", {{"evals_per_tick", 1}, {"primer", "zero"}}},
      {"observation", obs},
      {"robot", robot_name},
      {"control_hz", 50}};
  if (kind == "ddpm") cfg["inference"] = {{"sampler", "ddpm"}, {"steps", 4}, {"execute", 2}};  // a plan every 2 ticks
  if (kind == "ddim") cfg["inference"] = {{"sampler", "ddim"}, {"steps", 2}, {"execute", 1}};  // a plan every tick
  if (kind == "mlp") {
    cfg["model"] = {{"kind", "mlp"}, {"obs_dim", od}, {"action_dim", ad}, {"obs_horizon", to}, {"hidden_dim", d}, {"n_layers", 2}};
    cfg.erase("schedule");
    cfg.erase("inference");
  }
  hdc::write_safetensors(path, t, {{"hdc.config", cfg.dump()}});
  return path;
}


}  // namespace

TEST_CASE("track: the robot starts on the reference and is scored at the control rate", "[sim][track]") {
  const hdc::ReferenceMotion ref(wave_clip(0.5), robot(), 0.02);
  Sim sim(sim_model(), SimOptions{});
  ReferencePdPolicy pd(ref);
  const TrackResult r = track_motion(sim, pd, ref, "wave");
  CHECK(r.metrics.total_frames == ref.num_frames());
  CHECK(r.metrics.frames == ref.num_frames());
  CHECK(r.metrics.success);
  CHECK(r.tick_seconds.size() == static_cast<size_t>(ref.num_frames() - 1));
  CHECK(r.metrics.sums.mpjpe_g_mm() > 0.0);
  CHECK(r.metrics.sums.mpjpe_g_mm() < 100.0);
  // Frame 0: MuJoCo and the URDF FK of the reference agree on every body.
  MotionScorer first(23);
  sim.reset(ref.frame(0).root_pos, ref.frame(0).root_quat, ref.frame(0).q);
  first.reset("f0", 1);
  first.add_frame(sim.body_positions(), ref.frame(0).body_pos);
  CHECK(first.result().sums.mpjpe_g_mm() < 0.01);
}

TEST_CASE("track: a simulator policy is the core's hdc::Policy, bound to its episode", "[sim][track]") {
  const hdc::ReferenceMotion ref(wave_clip(0.5), robot(), 0.02);
  Sim sim(sim_model(), SimOptions{});
  const hdc::MotionSample& f0 = ref.frame(0);
  sim.reset(f0.root_pos, f0.root_quat, f0.q, f0.qd, 0);
  ReferencePdPolicy pd(ref);
  hdc::Policy& core = pd;
  Eigen::VectorXd targets(19);
  // Not bound yet: refused, not a crash.
  CHECK(core.reset(sim.state()) == hdc::Status::State);
  CHECK(core.act(sim.state(), 0.0, targets) == hdc::Status::State);
  pd.bind(sim, ref);
  REQUIRE(core.reset(sim.state()) == hdc::Status::Ok);
  // Tick k at t = k·control_dt aims at the reference at (k + 1)·control_dt.
  REQUIRE(core.act(sim.state(), 3 * sim.control_dt(), targets) == hdc::Status::Ok);
  CHECK((targets - ref.frame(4).q).cwiseAbs().maxCoeff() < 1e-12);
  Eigen::VectorXd short_targets(18);
  CHECK(core.act(sim.state(), 0.0, short_targets) == hdc::Status::Shape);
}

TEST_CASE("track: PD alone falls within a few seconds and the failure is recorded", "[sim][track]") {
  const hdc::ReferenceMotion ref(wave_clip(4.0), robot(), 0.02);
  Sim sim(sim_model(), SimOptions{});
  ReferencePdPolicy pd(ref);
  const TrackResult r = track_motion(sim, pd, ref, "wave");
  CHECK_FALSE(r.metrics.success);
  CHECK(r.metrics.fail_frame > 10);
  CHECK(r.metrics.frames == r.metrics.fail_frame + 1);
}

TEST_CASE("track: weights-file policy runs through Controller and ObservationBuilder, seeded", "[sim][track]") {
  const fs::path dir = temp_dir();
  const std::string w = write_tiny_model((dir / "tiny_3point.safetensors").string(), "3point");
  const hdc::ReferenceMotion ref(wave_clip(0.4), robot(), 0.02);
  const auto run = [&](Env env, uint64_t seed, double level = -1) {
    SimOptions o = SimOptions::for_env(env, seed);
    if (level >= 0) o.obs_noise_level = level;
    Sim sim(sim_model(), o);
    ControllerPolicyOptions po;
    po.obs_noise_level = o.obs_noise_level;
    po.seed = seed;
    ControllerPolicy p(w, robot(), ref, po);
    CHECK(p.observation_builder().dim() == 71);
    const TrackResult r = track_motion(sim, p, ref, "wave", 2);
    return std::make_pair(r.metrics, p.last_observation());
  };
  const auto a = run(Env::Dr, 4), b = run(Env::Dr, 4), n = run(Env::DrNoise, 4);
  CHECK(a.first.frames == ref.num_frames());
  CHECK(a.first.sums.mpjpe_g_mm() == b.first.sums.mpjpe_g_mm());
  CHECK(a.second == b.second);
  CHECK(a.second != n.second);  // dr_noise perturbs the observation
  CHECK(run(Env::DrNoise, 4, 0.0).second == a.second);  // level 0: no noise
  CHECK(run(Env::DrNoise, 4, 0.5).second != n.second);  // another level, another run
  // The full-body observation (J = 23) also loads.
  const std::string wf = write_tiny_model((dir / "tiny_full.safetensors").string(), "full");
  CHECK(ControllerPolicy(wf, robot(), ref).observation_builder().dim() == 251);
  fs::remove_all(dir);
}

// The shipped models fit the H1 and its goal sets, and the README's demo stays true: HDC-full
// tracks the committed wave motion to the end (nominal simulator, seed 0, as hdc-track runs it).
TEST_CASE("track: every model kind (hdc, mlp, ddpm, ddim) runs closed loop through ControllerPolicy", "[sim][track][mlp][ddpm][ddim]") {
  const fs::path dir = temp_dir();
  const hdc::ReferenceMotion ref(wave_clip(0.4), robot(), 0.02);
  // Denoiser calls per tick by the tick rule: streaming E = 1; ddpm 4 calls per plan, a plan per
  // 2 ticks; ddim 2 calls every tick; the MLP none.
  for (const auto& [kind, calls_per_tick] : std::vector<std::pair<std::string, double>>{
           {"hdc", 1.0}, {"mlp", 0.0}, {"ddpm", 2.0}, {"ddim", 2.0}}) {
    INFO(kind);
    const std::string w = write_tiny_model((dir / (kind + ".safetensors")).string(), "3point", "unitree_h1", nullptr, kind);
    Sim sim(sim_model(), SimOptions::for_env(Env::Dr, 3));
    ControllerPolicyOptions po;
    po.seed = 3;
    ControllerPolicy p(w, robot(), ref, po);
    const TrackResult r = track_motion(sim, p, ref, "wave", 1);
    CHECK(r.metrics.frames == ref.num_frames());  // near home (act_std 0.02): stands the 0.4 s
    CHECK(std::isfinite(r.metrics.sums.mpjpe_g_mm()));
    const double ticks = static_cast<double>(r.tick_seconds.size());
    CHECK(static_cast<double>(p.denoiser_calls()) == Approx(calls_per_tick * ticks).margin(2.0));
    // The same seed gives the same run (stochastic DDPM / DDIM draw from the controller's seed).
    Sim sim2(sim_model(), SimOptions::for_env(Env::Dr, 3));
    ControllerPolicy p2(w, robot(), ref, po);
    CHECK(track_motion(sim2, p2, ref, "wave", 1).metrics.sums.mpjpe_g_mm() == r.metrics.sums.mpjpe_g_mm());
  }
  fs::remove_all(dir);
}

TEST_CASE("track: shipped weights load for the H1, HDC-full tracks the README demo motion", "[sim][track]") {
  const auto ref = hdc::ReferenceMotion::load_csv(HDC_SOURCE_DIR "/examples/motions/train_00002_wave.csv", robot());
  const SimOptions o = SimOptions::for_env(Env::Clean, 0);
  {
    ControllerPolicy p3(HDC_SOURCE_DIR "/weights/h1-3point.safetensors", robot(), ref);
    CHECK(p3.observation_builder().dim() == 71 + 1 + 19);  // with the latency and prev_action terms
    CHECK(p3.observation_builder().has_latency_term());
    CHECK(p3.observation_builder().has_prev_action_term());
  }
  Sim sim(sim_model(), o);
  ControllerPolicy p(HDC_SOURCE_DIR "/weights/h1-full.safetensors", robot(), ref);
  CHECK(p.observation_builder().dim() == 252);
  CHECK(p.controller().model().config().inference.sampling == hdc::Sampling::Deterministic);  // as measured
  const TrackResult r = track_motion(sim, p, ref, "wave");
  INFO("fail_frame " << r.metrics.fail_frame << " of " << ref.num_frames());
  CHECK(r.metrics.success);
  CHECK(r.metrics.frames == ref.num_frames());
  CHECK(r.metrics.sums.mpjpe_mm() < 20.0);  // hdc-track: 6.0 mm
}

TEST_CASE("track: a model with the latency term is told each episode's latency, or a fixed one", "[sim][track]") {
  const fs::path dir = temp_dir();
  const std::string w = write_tiny_model((dir / "lat.safetensors").string(), "3point", "unitree_h1", true);
  const hdc::ReferenceMotion ref(wave_clip(0.2), robot(), 0.02);
  Sim sim(sim_model(), SimOptions::for_env(Env::Dr, 4));
  ControllerPolicyOptions seed4;
  seed4.seed = 4;
  ControllerPolicy p(w, robot(), ref, seed4);
  REQUIRE(p.observation_builder().dim() == 72);
  track_motion(sim, p, ref, "wave", 2);
  CHECK(sim.dr().latency_s >= 0.03);
  CHECK(p.last_observation()[71] == static_cast<float>(sim.dr().latency_s));
  ControllerPolicyOptions told50 = seed4;
  told50.told_latency_s = 0.05;
  ControllerPolicy told(w, robot(), ref, told50);
  track_motion(sim, told, ref, "wave", 3);
  CHECK(told.last_observation()[71] == 0.05f);
  CHECK(std::vector<float>(p.last_observation().begin(), p.last_observation().begin() + 71) !=
        std::vector<float>(71, 0.0f));
  // "latency" must be a boolean, and obs_dim must count the term.
  const std::string bad = write_tiny_model((dir / "bad.safetensors").string(), "3point", "unitree_h1", "yes");
  CHECK_THROWS_WITH(ControllerPolicy(bad, robot(), ref), Catch::Contains("observation.latency") && Catch::Contains("bad.safetensors"));
  const std::string off = write_tiny_model((dir / "off.safetensors").string(), "3point", "unitree_h1", false);
  CHECK(ControllerPolicy(off, robot(), ref).observation_builder().dim() == 71);
  fs::remove_all(dir);
}

TEST_CASE("track: weights for another robot or observation are refused by name", "[sim][track]") {
  const fs::path dir = temp_dir();
  const hdc::ReferenceMotion ref(wave_clip(0.2), robot(), 0.02);
  const std::string w = write_tiny_model((dir / "g1.safetensors").string(), "3point", "unitree_g1");
  CHECK_THROWS_WITH(ControllerPolicy(w, robot(), ref), Catch::Contains("robot") && Catch::Contains("unitree_g1"));
  fs::remove_all(dir);
}

namespace {
// `words` parsed as hdc-eval's command line with the options `names` declared.
Args parsed_args(std::vector<std::string> words, const std::vector<std::string>& names) {
  std::vector<hdc::cli::Option> options;
  for (const auto& n : names) options.push_back({n, "V", "an option under test"});
  Args a("hdc-eval", "The tools' shared options under test.", options);
  words.insert(words.begin(), "hdc-eval");
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  REQUIRE(a.parse(static_cast<int>(argv.size()), argv.data()) == std::nullopt);
  return a;
}
}  // namespace

TEST_CASE("tools: --sampling picks the controllers' sampling, the model's without the flag", "[sim][tools]") {
  auto parse = [](std::vector<std::string> words) {
    return sim_options_from_args(parsed_args(std::move(words), {"sampling", "env", "seed"}));
  };
  CHECK_FALSE(parse({}).policy_sampling.has_value());
  CHECK(parse({"--sampling", "deterministic"}).policy_sampling == hdc::Sampling::Deterministic);
  CHECK(parse({"--sampling", "stochastic", "--env", "dr", "--seed", "4"}).policy_sampling == hdc::Sampling::Stochastic);
  CHECK_THROWS_WITH(parse({"--sampling", "greedy"}), Catch::Contains("--sampling") && Catch::Contains("greedy"));
  const hdc::ReferenceMotion shape(wave_clip(0.2), robot(), 0.02);
  CHECK_THROWS_WITH(make_policy("oracle", {robot(), sim_model(), parse({"--sampling", "stochastic"})}, shape),
                    Catch::Contains("--sampling applies to a FILE.safetensors policy"));

  // Deterministic sampling takes the seed out of a clean rollout; stochastic keeps it in.
  const fs::path dir = temp_dir();
  const std::string w = write_tiny_model((dir / "tiny_3point.safetensors").string(), "3point");
  const hdc::ReferenceMotion ref(wave_clip(0.4), robot(), 0.02);
  const auto rollout = [&](uint64_t seed, hdc::Sampling sampling) {
    Sim sim(sim_model(), SimOptions::for_env(Env::Clean, 0));
    ControllerPolicyOptions po;
    po.seed = seed;
    po.sampling = sampling;
    ControllerPolicy p(w, robot(), ref, po);
    track_motion(sim, p, ref, "wave", 0, {}, 10);
    return std::vector<double>(sim.state().q.data(), sim.state().q.data() + sim.state().q.size());
  };
  CHECK(rollout(1, hdc::Sampling::Deterministic) == rollout(2, hdc::Sampling::Deterministic));
  CHECK(rollout(1, hdc::Sampling::Stochastic) != rollout(2, hdc::Sampling::Stochastic));
  fs::remove_all(dir);
}

TEST_CASE("tools: --obs-noise-terms keeps the paper's scale for the named terms only", "[sim][tools]") {
  auto parse = [](std::vector<std::string> words, Env env) {
    return obs_noise_scales_arg(parsed_args(std::move(words), {"obs-noise-terms"}), env);
  };
  const hdc::ObservationNoiseScales paper;
  const hdc::ObservationNoiseScales all = parse({}, Env::DrNoise), all2 = parse({"--obs-noise-terms", "all"}, Env::Clean);
  for (const auto& s : {all, all2})
    CHECK((s.dof_pos == paper.dof_pos && s.dof_vel == paper.dof_vel && s.ang_vel == paper.ang_vel &&
           s.gravity == paper.gravity && s.goal == paper.goal));
  const hdc::ObservationNoiseScales imu = parse({"--obs-noise-terms", "ang_vel,gravity"}, Env::DrNoise);
  CHECK((imu.dof_pos == 0 && imu.dof_vel == 0 && imu.goal == 0));
  CHECK((imu.ang_vel == paper.ang_vel && imu.gravity == paper.gravity));
  CHECK(parse({"--obs-noise-terms", "goal"}, Env::DrNoise).goal == paper.goal);
  CHECK_THROWS_WITH(parse({"--obs-noise-terms", "ang_vel,,goal"}, Env::DrNoise), Catch::Contains("unknown term ''"));
  CHECK_THROWS_WITH(parse({"--obs-noise-terms", "ang_vel,"}, Env::DrNoise), Catch::Contains("unknown term ''"));

  // The policy noises only those terms: with the goal alone noised, the first observation's
  // state part is exactly the clean one.
  const fs::path dir = temp_dir();
  const std::string w = write_tiny_model((dir / "tiny_3point.safetensors").string(), "3point");
  const hdc::ReferenceMotion ref(wave_clip(0.4), robot(), 0.02);
  const hdc::MotionSample& f0 = ref.frame(0);
  const auto first_obs = [&](double level, const hdc::ObservationNoiseScales& scales) {
    Sim sim(sim_model(), SimOptions::for_env(Env::Clean, 3));
    sim.reset(f0.root_pos, f0.root_quat, f0.q, f0.qd, 0);
    ControllerPolicyOptions po;
    po.obs_noise_level = level;
    po.noise_scales = scales;
    po.seed = 3;
    ControllerPolicy p(w, robot(), ref, po);
    p.bind(sim, ref);
    REQUIRE(p.reset(sim.state()) == hdc::Status::Ok);
    return p.last_observation();
  };
  const std::vector<float> o0 = first_obs(0.0, {}), o1 = first_obs(1.0, parse({"--obs-noise-terms", "goal"}, Env::DrNoise));
  REQUIRE(o0.size() == o1.size());
  const size_t state_dim = 2 * 19 + 6;
  int differ = 0;
  for (size_t i = 0; i < o0.size(); ++i) {
    if (i < state_dim) CHECK(o0[i] == o1[i]);
    differ += o0[i] != o1[i];
  }
  CHECK(differ > 0);
  fs::remove_all(dir);
}

TEST_CASE("tools: hdc-track and hdc-eval run, write design.md's JSON, reject bad input", "[sim][tools]") {
  const fs::path dir = temp_dir();
  fs::create_directories(dir / "motions");
  hdc::write_motion_csv((dir / "motions" / "a.csv").string(), wave_clip(0.3));
  hdc::write_motion_csv((dir / "motions" / "b.csv").string(), wave_clip(0.2));
  const std::string json = (dir / "eval.json").string();
  auto [rc, out] = run_tool("hdc-eval", "--policy reference_pd --motions " + (dir / "motions").string() +
                                            " --env dr --seed 1 --json " + json);
  INFO(out);
  REQUIRE(rc == 0);
  CHECK_THAT(out, Catch::Contains("E_g-mpjpe") && Catch::Contains("tick"));
  std::ifstream f(json);
  const nlohmann::json j = nlohmann::json::parse(f);
  for (const char* key : {"policy", "env", "motions", "success_rate", "mpjpe_g_mm", "mpjpe_mm", "acc_mm", "vel_mm",
                          "tick_ms_p50", "per_motion"})
    CHECK(j.contains(key));
  CHECK(j["motions"] == 2);
  CHECK(j["env"] == "dr");
  CHECK(j["obs_noise_level"] == 0.0);
  CHECK(j["per_motion"][0]["name"] == "a");
  for (const char* key : {"name", "success", "frames", "mpjpe_g_mm", "mpjpe_mm"}) CHECK(j["per_motion"][1].contains(key));
  for (const auto& m : j["per_motion"]) {  // dr: U(30, 90) ms, applied in 5-ms sim steps
    CHECK(m["latency_ms"].get<double>() >= 30.0 - 1e-9);
    CHECK(m["latency_ms"].get<double>() <= 90.0 + 1e-9);
    // The episode's whole DR sample, consistent with the applied latency.
    REQUIRE(m.contains("dr"));
    CHECK(std::abs(m["dr"]["latency_s"].get<double>() * 1e3 - m["latency_ms"].get<double>()) <= 2.5 + 1e-9);
    CHECK(m["dr"]["friction_scale"].get<double>() >= 0.6);
    CHECK(m["dr"]["kp_scale"].size() == 19);
  }
  CHECK(j["per_motion"][0]["dr"]["mass_scale"] != j["per_motion"][1]["dr"]["mass_scale"]);

  std::tie(rc, out) = run_tool("hdc-track", "--policy reference_pd --motion " + (dir / "motions" / "a.csv").string());
  CHECK(rc == 0);

  // Bad input: non-zero exit, one line naming the problem.
  const std::pair<std::string, std::string> bad[] = {
      {"hdc-track --policy reference_pd", "--motion"},
      {"hdc-track --policy reference_pd --motion /nonexistent.csv", "/nonexistent.csv"},
      {"hdc-track --policy nope --motion " + (dir / "motions" / "a.csv").string(), "nope"},
      {"hdc-track --policy reference_pd --motion " + (dir / "motions" / "a.csv").string() + " --env wet", "wet"},
      {"hdc-track --policy reference_pd --motion " + (dir / "motions" / "a.csv").string() + " --seed x", "--seed"},
      {"hdc-track --policy reference_pd --motion " + (dir / "motions" / "a.csv").string() + " --seed -1", "--seed"},
      {"hdc-track --policy reference_pd --motion " + (dir / "motions" / "a.csv").string() + " --seed 7x", "--seed"},
      {"hdc-track --policy reference_pd --motion " + (dir / "motions" / "a.csv").string() + " --fast", "--fast"},
      {"hdc-track --policy /nonexistent.safetensors --motion " + (dir / "motions" / "a.csv").string(), "/nonexistent.safetensors"},
      {"hdc-eval --policy reference_pd --motions /nonexistent_dir", "/nonexistent_dir"},
      {"hdc-eval --policy reference_pd --motions " + (dir / "motions").string() + " --env dr --obs-noise-level 0.5",
       "--obs-noise-level needs --env dr_noise"},
      {"hdc-eval --policy reference_pd --motions " + (dir / "motions").string() + " --env dr_noise --obs-noise-level -1",
       "--obs-noise-level"},
      {"hdc-track --policy reference_pd --motion " + (dir / "motions" / "a.csv").string() +
           " --env dr_noise --obs-noise-level nan", "--obs-noise-level"},
      {"hdc-eval --policy reference_pd --motions " + dir.string(), "no .csv"},
      {"hdc-eval --policy reference_pd --motions " + (dir / "motions").string() + " --env dr --dr-terms friction",
       "--dr-terms 'friction'"},
      {"hdc-eval --policy reference_pd --motions " + (dir / "motions").string() + " --dr-terms latency",
       "--dr-terms needs --env dr"},
      {"hdc-eval --policy reference_pd --motions " + (dir / "motions").string() + " --policy-latency-ms -5",
       "--policy-latency-ms"},
      {"hdc-eval --policy reference_pd --motions " + (dir / "motions").string() + " --env dr --obs-noise-terms ang_vel",
       "--obs-noise-terms needs --env dr_noise"},
      {"hdc-eval --policy reference_pd --motions " + (dir / "motions").string() +
           " --env dr_noise --obs-noise-terms ang_vel,imu", "unknown term 'imu'"},
      {"hdc-collect --motions " + (dir / "motions").string() + " --stage pretrain", "--out"},
      {"hdc-collect --motions " + (dir / "motions").string() + " --out " + (dir / "ds").string() +
           " --stage pretrain --jobs 0", "--jobs"},
      {"hdc-collect --motions " + (dir / "motions").string() + " --out " + (dir / "ds").string() +
           " --stage pretrain --action-noise lots", "--action-noise"},
      {"hdc-collect --motions " + (dir / "motions").string() + " --out " + (dir / "ds").string() + " --stage mid",
       "mid"},
      {"hdc-motions --out " + (dir / "gen").string() + " --count -3", "--count"},
      {"hdc-motions --out " + (dir / "gen").string() + " --families nope", "nope"},
      {"hdc-motions --count 2", "--out"},
  };
  for (const auto& [cmd, needle] : bad) {
    const auto sp = cmd.find(' ');
    std::tie(rc, out) = run_tool(cmd.substr(0, sp), cmd.substr(sp + 1));
    INFO(cmd << "\n" << out);
    CHECK(rc != 0);
    CHECK_THAT(out, Catch::Contains(needle));
    CHECK(std::count(out.begin(), out.end(), '\n') == 1);  // one line
  }
  fs::remove_all(dir);
}
