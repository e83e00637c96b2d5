// hdc-collect: a tiny oracle rollout dataset (2 short episodes), its .npy files and manifest,
// determinism, resume, and the .npy writer/reader.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "collect.h"
#include "controller_policy.h"
#include "sim_fixture.h"
#include "track.h"
#include "hdc/error.h"

namespace fs = std::filesystem;
using namespace hdc::sim;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(HDC_BINARY_DIR) / "test_collect" / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p;
}

std::vector<std::string> demo_motions() {
  const std::string d = std::string(HDC_SOURCE_DIR) + "/examples/motions/";
  return {d + "train_00000_punch.csv", d + "train_00001_squat.csv"};
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

template <class T>
std::vector<T> read_npy(const fs::path& p, const NpyHeader& h) {
  const std::string all = slurp(p);
  std::vector<T> v((all.size() - h.data_offset) / sizeof(T));
  std::memcpy(v.data(), all.data() + h.data_offset, v.size() * sizeof(T));
  return v;
}

CollectOptions tiny(CollectStage stage) {
  CollectOptions o;
  o.stage = stage;
  o.seed = 4;
  o.max_seconds = 1.0;  // 50 control ticks per episode
  o.episodes_per_shard = 1;
  o.jobs = 2;
  return o;
}

}  // namespace

TEST_CASE("collect: npy writer and header parser agree", "[collect]") {
  const fs::path dir = scratch("npy");
  fs::create_directories(dir);
  const std::vector<float> a = {1, 2, 3, 4, 5, 6};
  write_npy((dir / "a.npy").string(), "<f4", {2, 3}, a.data(), a.size() * sizeof(float));
  const auto h = read_npy_header((dir / "a.npy").string());
  CHECK(h.descr == "<f4");
  CHECK_FALSE(h.fortran_order);
  CHECK(h.shape == std::vector<long>{2, 3});
  CHECK(h.data_offset % 64 == 0);
  CHECK(read_npy<float>(dir / "a.npy", h) == a);
  const std::vector<int64_t> e = {7};
  write_npy((dir / "e.npy").string(), "<i8", {1}, e.data(), sizeof(int64_t));
  const auto he = read_npy_header((dir / "e.npy").string());
  CHECK(he.shape == std::vector<long>{1});
  CHECK(slurp(dir / "e.npy").substr(10, he.data_offset - 10).find("'shape': (1,)") != std::string::npos);
  std::ofstream(dir / "bad.npy") << "not numpy";
  CHECK_THROWS_AS(read_npy_header((dir / "bad.npy").string()), hdc::Error);
  CHECK_THROWS_AS(read_npy_header((dir / "missing.npy").string()), hdc::Error);
}

TEST_CASE("collect: a tiny pre-training run writes the hdc-dataset-v1 layout", "[collect]") {
  const fs::path out = scratch("pre");
  const auto r = collect_dataset(demo_motions(), out.string(), tiny(CollectStage::Pretrain));
  REQUIRE(r.shards.size() == 2);
  std::ifstream mf(out / "manifest.json");
  const auto m = nlohmann::json::parse(mf);
  CHECK(m.at("format") == "hdc-dataset-v1");
  CHECK(m.at("stage") == "pretrain");
  CHECK(m.at("control_hz") == 50);
  CHECK(m.at("action_dim") == 19);
  CHECK(m.at("obs_dims").at("3point") == 71);
  CHECK(m.at("obs_dims").at("full") == 251);
  CHECK(m.at("collect").at("frames_per_s").get<double>() > 0);
  long total = 0;
  for (const auto& s : m.at("shards")) {
    const fs::path d = out / s.at("name").get<std::string>();
    const long n = s.at("frames"), eps = s.at("episodes");
    total += n;
    CHECK(eps == 1);
    CHECK(n == 50);  // the oracle keeps the robot up for a second of a demo motion
    const auto h3 = read_npy_header((d / "obs_3point.npy").string());
    const auto hf = read_npy_header((d / "obs_full.npy").string());
    const auto ha = read_npy_header((d / "action.npy").string());
    const auto he = read_npy_header((d / "episode_ends.npy").string());
    CHECK(h3.descr == "<f4");
    CHECK(h3.shape == std::vector<long>{n, 71});
    CHECK(hf.shape == std::vector<long>{n, 251});
    CHECK(ha.shape == std::vector<long>{n, 19});
    // The targets sent to the robot: the label plus the episode's action noise, within the limits.
    const auto hx = read_npy_header((d / "executed_action.npy").string());
    REQUIRE(hx.shape == ha.shape);
    const auto act = read_npy<float>(d / "action.npy", ha), exe = read_npy<float>(d / "executed_action.npy", hx);
    double max_diff = 0;
    for (std::size_t i = 0; i < act.size(); ++i) max_diff = std::max(max_diff, std::abs(double(act[i]) - exe[i]));
    CHECK(max_diff > 0);
    CHECK(max_diff < 0.5);
    CHECK(he.descr == "<i8");
    CHECK(he.shape == std::vector<long>{eps});
    CHECK(fs::file_size(d / "obs_full.npy") == hf.data_offset + static_cast<std::size_t>(n) * 251 * 4);
    const auto ends = read_npy<int64_t>(d / "episode_ends.npy", he);
    CHECK(ends.back() == n);
    // Both goal sets share s_t (44 values: q, q̇, ω, gravity) — no observation noise here.
    const auto o3 = read_npy<float>(d / "obs_3point.npy", h3);
    const auto of = read_npy<float>(d / "obs_full.npy", hf);
    for (int i = 0; i < 44; ++i) CHECK(o3[static_cast<std::size_t>(i)] == of[static_cast<std::size_t>(i)]);
    // At t = 0 the robot stands at home: gravity in the IMU frame is (0, 0, -1).
    CHECK(o3[43] == Approx(-1.0).margin(1e-3));
  }
  CHECK(total == r.frames);

  // Same settings again: everything resumes, nothing is recollected.
  const auto again = collect_dataset(demo_motions(), out.string(), tiny(CollectStage::Pretrain));
  CHECK(again.frames_this_run == 0);
  CHECK(again.frames == r.frames);
  for (const auto& s : again.shards) CHECK(s.resumed);
  // Other settings into the same folder: refused.
  auto other = tiny(CollectStage::Pretrain);
  other.seed = 5;
  CHECK_THROWS_AS(collect_dataset(demo_motions(), out.string(), other), hdc::Error);

  // Deterministic: a fresh run with one job gives the same bytes.
  const fs::path out2 = scratch("pre2");
  auto one = tiny(CollectStage::Pretrain);
  one.jobs = 1;
  collect_dataset(demo_motions(), out2.string(), one);
  CHECK(slurp(out / "shard-00001" / "action.npy") == slurp(out2 / "shard-00001" / "action.npy"));
  CHECK(slurp(out / "shard-00000" / "obs_full.npy") == slurp(out2 / "shard-00000" / "obs_full.npy"));

  // numpy reads it (when this machine has numpy).
  if (std::system("python3 -c 'import numpy' > /dev/null 2>&1") == 0) {
    const std::string cmd = "python3 -c \"import numpy as np, json, sys; d='" + out.string() +
                            "'; m=json.load(open(d+'/manifest.json')); s=m['shards'][0]; p=d+'/'+s['name']+'/'; "
                            "a=np.load(p+'obs_3point.npy'); b=np.load(p+'obs_full.npy'); c=np.load(p+'action.npy'); "
                            "e=np.load(p+'episode_ends.npy'); "
                            "sys.exit(0 if a.shape==(s['frames'],71) and b.shape==(s['frames'],251) and "
                            "c.shape==(s['frames'],19) and e.dtype==np.int64 and e[-1]==s['frames'] and "
                            "a.dtype==np.float32 else 1)\"";
    CHECK(std::system(cmd.c_str()) == 0);
  }
}

TEST_CASE("collect: post-training adds observation noise to the recorded observations only", "[collect]") {
  const fs::path pre = scratch("pre_nodr"), post = scratch("post_nodr");
  auto a = tiny(CollectStage::Pretrain);
  a.domain_randomization = false;
  a.action_noise_max = 0;
  a.max_episodes = 1;
  auto b = a;
  b.stage = CollectStage::Posttrain;
  collect_dataset(demo_motions(), pre.string(), a);
  collect_dataset(demo_motions(), post.string(), b);
  const auto h = read_npy_header((pre / "shard-00000" / "obs_3point.npy").string());
  const auto o_pre = read_npy<float>(pre / "shard-00000" / "obs_3point.npy", h);
  const auto o_post = read_npy<float>(post / "shard-00000" / "obs_3point.npy", h);
  REQUIRE(o_pre.size() == o_post.size());
  // q noise is U(-0.01, 0.01): different, but close.
  double max_dq = 0;
  for (int i = 0; i < 19; ++i) max_dq = std::max(max_dq, static_cast<double>(std::abs(o_pre[i] - o_post[i])));
  CHECK(max_dq > 0);
  CHECK(max_dq <= 0.0100001);
  // The robot, the oracle and its labels are unaffected by the observation noise; without
  // action noise the robot gets exactly the labels.
  CHECK(slurp(pre / "shard-00000" / "action.npy") == slurp(post / "shard-00000" / "action.npy"));
  const auto ha = read_npy_header((pre / "shard-00000" / "action.npy").string());
  CHECK(read_npy<float>(pre / "shard-00000" / "action.npy", ha) ==
        read_npy<float>(pre / "shard-00000" / "executed_action.npy", ha));
}

TEST_CASE("collect: --dr-range narrows the data ranges, the manifest and episodes record them", "[collect]") {
  const fs::path out = scratch("dr_range");
  auto o = tiny(CollectStage::Pretrain);
  o.max_episodes = 1;
  o.dr_range = "gain=0.75:0.8,latency_ms=50:60";
  collect_dataset(demo_motions(), out.string(), o);
  std::ifstream mf(out / "manifest.json");
  const auto m = nlohmann::json::parse(mf);
  const auto& c = m.at("collect");
  CHECK(c.at("settings").at("dr_range") == o.dr_range);
  CHECK(c.at("dr_ranges").at("gain_scale") == nlohmann::json::array({0.75, 0.8}));
  CHECK(c.at("dr_ranges").at("latency_s")[0].get<double>() == Approx(0.05));
  CHECK(c.at("dr_ranges").at("mass_scale") == nlohmann::json::array({0.7, 1.3}));  // untouched
  std::ifstream ef(out / "shard-00000" / "episodes.json");
  const auto eps = nlohmann::json::parse(ef);
  const auto& dr = eps.at("episodes")[0].at("dr");
  for (const auto& k : dr.at("kp_scale")) CHECK((k.get<double>() >= 0.75 && k.get<double>() < 0.8));
  CHECK(dr.at("latency_s").get<double>() >= 0.05);
  CHECK(dr.at("mass_scale").size() == 20);
  // Another range into the same folder is other settings: refused, the data kept.
  auto other = o;
  other.dr_range = "gain=0.9:1";
  CHECK_THROWS_AS(collect_dataset(demo_motions(), out.string(), other), hdc::Error);
  auto bad = o;
  bad.dr_range = "gain=0.9";
  CHECK_THROWS_AS(collect_dataset(demo_motions(), scratch("dr_range_bad").string(), bad), hdc::Error);
  bad.dr_range = "gain=0.8:0.9";
  bad.domain_randomization = false;
  CHECK_THROWS_AS(collect_dataset(demo_motions(), scratch("dr_range_bad").string(), bad), hdc::Error);
}

namespace {

// Forwards to a ControllerPolicy and keeps every tick's targets.
class RecordingPolicy final : public SimPolicy {
 public:
  explicit RecordingPolicy(ControllerPolicy& p) : p_(p) {}
  std::string name() const override { return p_.name(); }
  void bind(Sim& sim, const hdc::ReferenceMotion& ref) override { p_.bind(sim, ref); }
  hdc::Status reset(const hdc::RobotState& state) override { return p_.reset(state); }
  hdc::Status act(const hdc::RobotState& state, double time, Eigen::Ref<Eigen::VectorXd> t) override {
    const hdc::Status st = p_.act(state, time, t);
    for (Eigen::Index j = 0; j < t.size(); ++j) targets.push_back(static_cast<float>(t[j]));
    return st;
  }
  std::vector<float> targets;

 private:
  ControllerPolicy& p_;
};

}  // namespace

TEST_CASE("collect: with an executor the learned policy acts and the oracle labels", "[collect]") {
  const std::string weights = HDC_SOURCE_DIR "/weights/h1-full.safetensors";
  auto o = tiny(CollectStage::Pretrain);
  o.domain_randomization = false;
  o.action_noise_max = 0;
  o.max_episodes = 1;
  o.executor = weights;
  const fs::path out = scratch("executor");
  collect_dataset(demo_motions(), out.string(), o);
  const fs::path d = out / "shard-00000";
  const auto ha = read_npy_header((d / "action.npy").string());
  REQUIRE(ha.shape == std::vector<long>{50, 19});
  const auto label = read_npy<float>(d / "action.npy", ha), executed = read_npy<float>(d / "executed_action.npy", ha);
  // What hdc-eval's rollout of the same weights sends in the nominal simulator, tick by tick.
  const auto ref = hdc::ReferenceMotion::load_csv(demo_motions()[0], hdc_test::robot());
  Sim sim(hdc_test::sim_model(), SimOptions::for_env(Env::Clean, o.seed));
  ControllerPolicy learner(weights, hdc_test::robot(), ref);
  RecordingPolicy rec(learner);
  track_motion(sim, rec, ref, "punch", 0, {}, 51);
  REQUIRE(rec.targets.size() == executed.size());
  double max_diff = 0, label_gap = 0;
  for (std::size_t i = 0; i < executed.size(); ++i) {
    max_diff = std::max(max_diff, static_cast<double>(std::abs(executed[i] - rec.targets[i])));
    label_gap = std::max(label_gap, static_cast<double>(std::abs(executed[i] - label[i])));
  }
  CHECK(max_diff < 1e-5);
  CHECK(label_gap > 1e-3);  // the labels are the oracle's, not the learner's
  std::ifstream mf(out / "manifest.json");
  const auto st = nlohmann::json::parse(mf).at("collect").at("settings");
  CHECK(st.at("executor") == "h1-full.safetensors");
  CHECK(st.at("executor_mix") == 1.0);
  // Half the learner's correction: executed = label + 0.5 (learned - label).
  auto half = o;
  half.executor_mix = 0.5;
  const fs::path out_half = scratch("executor_half");
  collect_dataset(demo_motions(), out_half.string(), half);
  const auto l2 = read_npy<float>(out_half / "shard-00000" / "action.npy", ha);
  const auto e2 = read_npy<float>(out_half / "shard-00000" / "executed_action.npy", ha);
  CHECK(l2[0] == label[0]);  // the first tick: same state, so the same label
  CHECK(e2 != executed);
  // Bad settings are refused before anything is written.
  auto bad = o;
  bad.executor_mix = 0;
  CHECK_THROWS_AS(bad.validate(), hdc::Error);
  bad.executor_mix = 1.5;
  CHECK_THROWS_AS(bad.validate(), hdc::Error);
  bad = tiny(CollectStage::Pretrain);
  bad.executor_mix = 0.5;  // without an executor
  CHECK_THROWS_AS(bad.validate(), hdc::Error);
  bad.executor_mix = 1.0;
  bad.executor = (out / "missing.safetensors").string();
  const fs::path none = scratch("executor_missing");
  try {
    collect_dataset(demo_motions(), none.string(), bad);
    FAIL("a missing executor file was accepted");
  } catch (const hdc::Error& e) {
    CHECK(std::string(e.what()).find("missing.safetensors") != std::string::npos);
  }
  CHECK_FALSE(fs::exists(none / "manifest.json"));
}

TEST_CASE("collect: bad input is reported", "[collect]") {
  CHECK_THROWS_AS(collect_dataset({}, scratch("none").string(), tiny(CollectStage::Pretrain)), hdc::Error);
  CHECK_THROWS_AS(collect_dataset({"/nonexistent.csv"}, scratch("none").string(), tiny(CollectStage::Pretrain)),
                  hdc::Error);
  auto bad = tiny(CollectStage::Pretrain);
  bad.jobs = 0;
  CHECK_THROWS_AS(bad.validate(), hdc::Error);
  CHECK_THROWS_AS(parse_collect_stage("finetune"), hdc::Error);
}

TEST_CASE("collect: correlated action noise moves the robot further than white noise", "[collect]") {
  auto none = tiny(CollectStage::Pretrain);
  none.domain_randomization = false;
  none.action_noise_max = 0;
  none.max_episodes = 1;
  auto white = none;
  white.action_noise_max = 0.1;  // σ ~ U(0, 0.1) per episode, the same draw for both runs
  auto ou = white;
  ou.action_noise_tau = 0.5;
  const fs::path pn = scratch("noise_none"), pw = scratch("noise_white"), po = scratch("noise_ou");
  collect_dataset(demo_motions(), pn.string(), none);
  collect_dataset(demo_motions(), pw.string(), white);
  collect_dataset(demo_motions(), po.string(), ou);
  const auto q_of = [](const fs::path& dir) {
    const auto h = read_npy_header((dir / "shard-00000" / "obs_3point.npy").string());
    return read_npy<float>(dir / "shard-00000" / "obs_3point.npy", h);
  };
  const auto qn = q_of(pn), qw = q_of(pw), qo = q_of(po);
  REQUIRE(qn.size() == qw.size());
  REQUIRE(qn.size() == qo.size());
  // Mean |q - q_noiseless| over joints and ticks: how far the executed noise moved the robot.
  const auto moved = [&](const std::vector<float>& q) {
    double sum = 0;
    const std::size_t n = q.size() / 71;
    for (std::size_t t = 0; t < n; ++t)
      for (std::size_t j = 0; j < 19; ++j) sum += std::abs(q[t * 71 + j] - qn[t * 71 + j]);
    return sum / (n * 19.0);
  };
  const double dw = moved(qw), d_ou = moved(qo);
  INFO("white " << dw << " rad, OU " << d_ou << " rad");
  CHECK(dw > 0);
  CHECK(d_ou > 1.25 * dw);  // measured 1.43 (the oracle corrects part of the drift)
  std::ifstream mf(po / "manifest.json");
  CHECK(nlohmann::json::parse(mf).at("collect").at("settings").at("action_noise_tau_s") == 0.5);
  std::ifstream wf(pw / "manifest.json");
  CHECK_FALSE(nlohmann::json::parse(wf).at("collect").at("settings").contains("action_noise_tau_s"));
  auto bad = ou;
  bad.action_noise_tau = -1;
  CHECK_THROWS_AS(bad.validate(), hdc::Error);
}

TEST_CASE("collect: with the sensing oracle the recorded state terms are the readings it acted on", "[collect]") {
  // Under the post-training noise the privileged run's two observation sets draw their state noise
  // apart; the sensing run records the one noised reading its oracle acted on in both.
  auto state_terms_agree = [](const fs::path& out) {
    const fs::path d = out / "shard-00000";
    const auto h3 = read_npy_header((d / "obs_3point.npy").string());
    const auto hf = read_npy_header((d / "obs_full.npy").string());
    const auto o3 = read_npy<float>(d / "obs_3point.npy", h3);
    const auto of = read_npy<float>(d / "obs_full.npy", hf);
    const std::size_t frames = o3.size() / 71;
    REQUIRE(frames > 10);
    bool agree = true;
    for (std::size_t f = 0; f < frames; ++f)
      for (std::size_t i = 0; i < 44; ++i) agree = agree && o3[f * 71 + i] == of[f * 251 + i];
    return agree;
  };
  CollectOptions o = tiny(CollectStage::Posttrain);
  o.max_episodes = 1;
  const fs::path priv = scratch("privileged-noise");
  collect_dataset(demo_motions(), priv.string(), o);
  CHECK_FALSE(state_terms_agree(priv));

  o.sensing_oracle = true;
  const fs::path sens = scratch("sensing");
  collect_dataset(demo_motions(), sens.string(), o);
  CHECK(state_terms_agree(sens));
  std::ifstream mf(sens / "manifest.json");
  const auto m = nlohmann::json::parse(mf);
  CHECK(m.at("collect").at("settings").at("oracle") == "sensing");
  // The readings are noised: gravity is not the unit vector a clean reading is.
  const fs::path d = sens / "shard-00000";
  const auto h3 = read_npy_header((d / "obs_3point.npy").string());
  const auto o3 = read_npy<float>(d / "obs_3point.npy", h3);
  const double norm = std::sqrt(o3[41] * o3[41] + o3[42] * o3[42] + o3[43] * o3[43]);
  CHECK(std::abs(norm - 1.0) > 1e-4);
}
