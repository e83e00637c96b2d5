// hdc-bench — control-tick latency of hdc::Controller (one thread) for the tiny and the
// paper-size model with E = 1 and E = 2, beside PyTorch eager on the same weights
// (bench/torch_eager.py, torch.set_num_threads(1), no_grad), plus model/controller memory and
// the machine's limits measured in the same run (bench/bounds.h): weight bytes read per tick
// against a streaming read of the arena's size, multiply-adds against a register-only loop.
//
// `hdc-bench --help` lists the options (docs/tools.md, docs/performance.md).
//
// Without --model it writes four random models (the same weights go to PyTorch) to a temporary
// directory: "tiny" (d 64, 4 heads, 2 + 2 layers, ffn 256), "paper" (d 256, 8 heads,
// 4 + 4 layers, ffn 1024), both obs_dim 71, action_dim 19, T_o = T_a = 4, N = 16, and
// "paper-bf16" (paper's weights stored as BF16, which the runtime streams as BF16) and
// "paper-int8" (paper's weights as INT8 weight-only, hdc::quantize_int8: PyTorch gets their
// dequantized float32 values).
//
// The baselines (docs/design.md, "Baselines"): --kind mlp writes one random MLP ("mlp": T_o 4,
// 512 x 2 hidden); --sampler ddpm|ddim writes "tiny-SAMPLER" and "paper-SAMPLER" (N = 16,
// --steps, --execute). Files given with --model run as they are, whatever their kind. Every row
// reports the measured denoiser calls per tick (mean); PyTorch timing is the streaming DiT's only.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "cli.h"
#include "hdc/controller.h"
#include "hdc/error.h"
#include "hdc/rng.h"

#include "bounds.h"


namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

// A failed measurement (exit 1 through hdc::cli::run_main).
[[noreturn]] void fail(const std::string& msg) { throw hdc::Error(hdc::Status::Internal, msg); }

struct Stats {
  double p50 = 0, p99 = 0, p999 = 0, max = 0, mean = 0;
  size_t n = 0;
};

Stats stats(std::vector<double> ms) {
  Stats s;
  s.n = ms.size();
  if (ms.empty()) return s;
  std::sort(ms.begin(), ms.end());
  auto q = [&](double p) { return ms[std::min(ms.size() - 1, static_cast<size_t>(std::ceil(p * ms.size())) - 1)]; };
  s.p50 = q(0.5);
  s.p99 = q(0.99);
  s.p999 = q(0.999);
  s.max = ms.back();
  double sum = 0;
  for (double v : ms) sum += v;
  s.mean = sum / ms.size();
  return s;
}

// ---- models ----------------------------------------------------------------------------
hdc::HdcConfig bench_config(bool paper) {
  hdc::HdcConfig c;
  c.model.obs_dim = 71;
  c.model.action_dim = 19;
  c.model.obs_horizon = 4;
  c.model.action_horizon = 4;
  c.model.d_model = paper ? 256 : 64;
  c.model.n_heads = paper ? 8 : 4;
  c.model.n_enc_layers = paper ? 4 : 2;
  c.model.n_dec_layers = paper ? 4 : 2;
  c.model.ffn_dim = paper ? 1024 : 256;
  c.schedule.num_levels = 16;
  c.inference.evals_per_tick = 1;
  return c;
}

// PyTorch-default-like scales (uniform ±1/√fan_in), unit LayerNorm gains, realistic stats.
// dtype BF16 stores the same weights rounded to bf16: the runtime keeps them in bf16; I8
// stores their INT8 weight-only form (the matrices I8 with row scales, the rest float32).
void write_random_model(const hdc::HdcConfig& c, const std::string& path, uint64_t seed,
                        hdc::DType dtype = hdc::DType::F32) {
  hdc::Rng rng(seed);
  std::map<std::string, hdc::Tensor> t;
  for (const auto& s : hdc::expected_tensors(c.model)) {
    hdc::Tensor x;
    x.shape = s.shape;
    int64_t n = 1;
    for (int64_t d : s.shape) n *= d;
    x.data.resize(static_cast<size_t>(n));
    const bool norm_gain = s.name.find("norm") != std::string::npos && s.name.find("weight") != std::string::npos;
    const bool is_std = s.name.find("_std") != std::string::npos;
    const double fan_in = s.shape.size() == 2 ? static_cast<double>(s.shape[1]) : static_cast<double>(c.model.d_model);
    for (auto& v : x.data) {
      if (is_std)
        v = static_cast<float>(0.5 + rng.uniform());
      else if (norm_gain || s.name == "ln_f.weight")
        v = 1.0f;
      else
        v = static_cast<float>(rng.uniform(-1.0, 1.0) / std::sqrt(fan_in));
    }
    t[s.name] = std::move(x);
  }
  if (dtype == hdc::DType::I8) t = hdc::quantize_int8(c.model, t);
  const std::vector<uint8_t> bytes = hdc::serialize_safetensors(
      t, {{"hdc.config", hdc::to_json(c)}}, dtype == hdc::DType::I8 ? hdc::DType::F32 : dtype);
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!f) fail("cannot write " + path);
}

struct Row {
  std::string model;
  std::string kind = "dit", sampler = "streaming";
  double calls_per_tick = 0;  // measured: denoiser calls / ticks
  int evals = 1;
  Stats cpp, torch_tick, torch_net;
  bool has_torch = false;
  size_t model_bytes = 0, controller_bytes = 0, weight_bytes_per_tick = 0;
  int64_t macs_per_tick = 0;
  int64_t params = 0;
  std::string kernel;
};

Stats time_controller(const std::shared_ptr<const hdc::Model>& m, int e, int warmup, int ticks, size_t* ctrl_bytes,
                      double* calls_per_tick) {
  hdc::ControllerParams p;
  p.evals_per_tick = e;
  p.seed = 1;
  hdc::Controller c(m, p);
  const int od = c.obs_dim();
  // 64 distinct, slowly varying raw frames around the normalization statistics.
  std::vector<float> frames(static_cast<size_t>(64) * od);
  for (int f = 0; f < 64; ++f)
    for (int i = 0; i < od; ++i)
      frames[static_cast<size_t>(f) * od + i] =
          m->obs_mean()[i] + m->obs_std()[i] * std::sin(0.1f * f + static_cast<float>(i));
  std::vector<float> action(static_cast<size_t>(c.action_dim()));
  if (c.reset(frames.data()) != hdc::Status::Ok) fail("controller reset failed");
  for (int t = 0; t < warmup; ++t) c.step(&frames[static_cast<size_t>(t % 64) * od], action.data());
  std::vector<double> ms(static_cast<size_t>(ticks));
  for (int t = 0; t < ticks; ++t) {
    const auto t0 = Clock::now();
    const hdc::Status s = c.step(&frames[static_cast<size_t>(t % 64) * od], action.data());
    ms[t] = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (s != hdc::Status::Ok) fail("controller step failed");
  }
  *ctrl_bytes = c.memory_bytes();
  *calls_per_tick = c.ticks() ? static_cast<double>(c.denoiser_calls()) / static_cast<double>(c.ticks()) : 0.0;
  return stats(ms);
}

Stats from_json(const json& j) {
  Stats s;
  s.p50 = j.at("p50");
  s.p99 = j.at("p99");
  s.p999 = j.at("p999");
  s.max = j.at("max");
  s.mean = j.at("mean");
  s.n = j.at("n");
  return s;
}

std::string loadavg() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return f ? a + " " + b + " " + c : "n/a";
}

json stats_json(const Stats& s) {
  return {{"p50_ms", s.p50}, {"p99_ms", s.p99}, {"p999_ms", s.p999}, {"max_ms", s.max}, {"mean_ms", s.mean}, {"ticks", s.n}};
}

// What the command line asks for.
struct BenchRun {
  int ticks = 5000, warmup = 500, torch_ticks = 1000;
  std::vector<std::string> models;
  bool torch = true;
  std::string python = "/usr/bin/python3", json_out, keep, kernel_s = "auto";
  hdc::Kernel kernel = hdc::Kernel::Auto;
  std::string kind = "dit", sampler = "streaming";  // the random models' (without --model)
  int steps = 0, execute = 4;                        // steps 0: N for ddpm, 4 for ddim
};

std::vector<hdc::cli::Option> options() {
  const BenchRun d;
  return {
      {"ticks", "N", "timed controller ticks per model and E, in [1, 100000000]", std::to_string(d.ticks)},
      {"warmup", "N", "untimed ticks first, in [0, 100000000]", std::to_string(d.warmup)},
      {"torch-ticks", "N", "PyTorch eager ticks per model and E, in [1, 100000000]", std::to_string(d.torch_ticks)},
      {"model", "FILE", "a model to time (repeatable)", "four random models: tiny, paper, paper-bf16, paper-int8", false, false, true},
      {"no-torch", "", "skip the PyTorch comparison"},
      {"python", "PATH", "the Python with torch for bench/torch_eager.py", d.python},
      {"kernel", "KERNEL", "auto, generic, avx2, avx512 or neon", d.kernel_s},
      {"json", "FILE", "also write the results as JSON to FILE"},
      {"keep", "DIR", "write the random models to DIR and keep them", "a temporary folder, removed"},
      {"kind", "KIND", "the random models' model.kind: dit or mlp (a random MLP, 512 x 2 hidden)", d.kind},
      {"sampler", "S", "the random DiTs' inference.sampler: streaming, ddpm or ddim", d.sampler},
      {"steps", "S", "ddpm / ddim: denoiser calls per plan (ddpm: N = 16; ddim: divides 16)", "16 (ddpm), 4 (ddim)"},
      {"execute", "K", "ddpm / ddim: actions executed per plan, in [1, 4]", std::to_string(d.execute)},
  };
}

BenchRun parse_run(const hdc::cli::Args& args) {
  BenchRun r;
  r.ticks = args.get_int("ticks", r.ticks, 1, 100000000);
  r.warmup = args.get_int("warmup", r.warmup, 0, 100000000);
  r.torch_ticks = args.get_int("torch-ticks", r.torch_ticks, 1, 100000000);
  r.models = args.get_all("model");
  r.torch = !args.has("no-torch");
  r.python = args.get_or("python", r.python);
  r.json_out = args.get_or("json", r.json_out);
  r.keep = args.get_or("keep", r.keep);
  r.kernel_s = args.get_or("kernel", r.kernel_s);
  if (r.kernel_s == "generic") r.kernel = hdc::Kernel::Generic;
  else if (r.kernel_s == "avx2") r.kernel = hdc::Kernel::Avx2;
  else if (r.kernel_s == "avx512") r.kernel = hdc::Kernel::Avx512;
  else if (r.kernel_s == "neon") r.kernel = hdc::Kernel::Neon;
  else if (r.kernel_s != "auto")
    throw hdc::Error(hdc::Status::InvalidArgument,
                     "--kernel must be auto, generic, avx2, avx512 or neon, got '" + r.kernel_s + "'");
  if (!hdc::kernel_supported(r.kernel))
    throw hdc::Error(hdc::Status::InvalidArgument, "--kernel " + r.kernel_s + " is not supported on this CPU");
  r.kind = args.get_or("kind", r.kind);
  r.sampler = args.get_or("sampler", r.sampler);
  if (r.kind != "dit" && r.kind != "mlp")
    throw hdc::Error(hdc::Status::InvalidArgument, "--kind must be dit or mlp, got '" + r.kind + "'");
  if (r.sampler != "streaming" && r.sampler != "ddpm" && r.sampler != "ddim")
    throw hdc::Error(hdc::Status::InvalidArgument, "--sampler must be streaming, ddpm or ddim, got '" + r.sampler + "'");
  if (r.kind == "mlp" && args.has("sampler"))
    throw hdc::Error(hdc::Status::InvalidArgument, "--sampler is for --kind dit (an MLP has no sampler)");
  r.steps = args.get_int("steps", r.sampler == "ddim" ? 4 : 16, 1, 16);
  r.execute = args.get_int("execute", r.execute, 1, 4);
  if ((args.has("steps") || args.has("execute")) && (r.kind == "mlp" || r.sampler == "streaming"))
    throw hdc::Error(hdc::Status::InvalidArgument, "--steps / --execute are for --sampler ddpm or ddim");
  if (!r.models.empty() && (args.has("kind") || args.has("sampler")))
    throw hdc::Error(hdc::Status::InvalidArgument, "--kind / --sampler choose the random models; a --model file "
                                                   "runs as its hdc.config says");
  return r;
}

// The measurements, the table, the JSON.
int run(const BenchRun& opt) {
  const int ticks = opt.ticks, warmup = opt.warmup, torch_ticks = opt.torch_ticks;
  std::vector<std::string> models = opt.models;
  const bool torch = opt.torch;
  const std::string &python = opt.python, &json_out = opt.json_out, &keep = opt.keep, &kernel_s = opt.kernel_s;
  const hdc::Kernel kernel = opt.kernel;
  namespace fs = std::filesystem;
  fs::path dir;
  if (models.empty() && (opt.kind == "mlp" || opt.sampler != "streaming")) {
    dir = keep.empty() ? fs::temp_directory_path() / ("hdc-bench-" + std::to_string(getpid())) : fs::path(keep);
    fs::create_directories(dir);
    if (opt.kind == "mlp") {
      hdc::HdcConfig c;
      c.model.kind = hdc::ModelKind::Mlp;
      c.model.obs_dim = 71;
      c.model.action_dim = 19;
      c.model.obs_horizon = 4;
      c.model.action_horizon = 1;
      c.model.hidden_dim = 512;
      c.model.n_layers = 2;
      const std::string p = (dir / "mlp.safetensors").string();
      write_random_model(c, p, 3);
      models.push_back(p);
    } else {
      for (bool paper : {false, true}) {
        hdc::HdcConfig c = bench_config(paper);
        c.inference.sampler = opt.sampler == "ddpm" ? hdc::Sampler::Ddpm : hdc::Sampler::Ddim;
        c.inference.steps = opt.steps;
        c.inference.execute = opt.execute;
        c.validate();  // a --steps that does not fit N = 16 is named here
        const std::string p = (dir / ((paper ? "paper-" : "tiny-") + opt.sampler + ".safetensors")).string();
        write_random_model(c, p, paper ? 2 : 1);
        models.push_back(p);
      }
    }
  } else if (models.empty()) {
    dir = keep.empty() ? fs::temp_directory_path() / ("hdc-bench-" + std::to_string(getpid())) : fs::path(keep);
    fs::create_directories(dir);
    for (bool paper : {false, true}) {
      const std::string p = (dir / (paper ? "paper.safetensors" : "tiny.safetensors")).string();
      write_random_model(bench_config(paper), p, paper ? 2 : 1);
      models.push_back(p);
    }
    const std::string p16 = (dir / "paper-bf16.safetensors").string();
    write_random_model(bench_config(true), p16, 2, hdc::DType::BF16);
    models.push_back(p16);
    const std::string p8 = (dir / "paper-int8.safetensors").string();
    write_random_model(bench_config(true), p8, 2, hdc::DType::I8);
    models.push_back(p8);
  }
  // Every model loaded (and so checked) before the first measurement.
  std::vector<std::shared_ptr<const hdc::Model>> loaded;
  for (const std::string& path : models) loaded.push_back(hdc::Model::load(path, kernel));
  const std::string load0 = loadavg();
  std::fprintf(stderr, "hdc-bench: load average %s; measuring read bandwidth...\n", load0.c_str());
  const double bw_dram = hdc_bench::read_gbs(size_t(512) << 20, 5);
  const double mac_rate = hdc_bench::mac_rate(kernel);

  const fs::path script = fs::path(HDC_SOURCE_DIR) / "bench" / "torch_eager.py";
  std::vector<Row> rows;
  std::vector<double> bw_at_size;
  for (size_t mi = 0; mi < models.size(); ++mi) {
    const std::string& path = models[mi];
    const std::shared_ptr<const hdc::Model>& m = loaded[mi];
    const bool mlp = m->kind() == hdc::ModelKind::Mlp;
    const bool streaming = !mlp && m->sampler() == hdc::Sampler::Streaming;
    const int n_per = streaming ? m->schedule().num_levels() / m->model_config().action_horizon : 1;
    // A streaming read of a buffer as large as this model's arena, right before its ticks: what
    // the caches give a tick that reads the arena again and again.
    const double bw_model = hdc_bench::read_gbs(mlp ? m->mlp().weight_bytes() : m->dit().weight_bytes(), 20);
    // Streaming: E = 1 and 2; the other kinds: their own rule, one row (E shown as 0).
    for (int e : streaming ? std::vector<int>{1, 2} : std::vector<int>{0}) {
      if (streaming && n_per % e != 0) continue;
      Row r;
      r.model = fs::path(path).stem().string();
      r.kind = hdc::model_kind_name(m->kind());
      r.sampler = mlp ? "" : hdc::sampler_name(m->sampler());
      r.evals = e;
      r.params = m->num_params();
      r.kernel = hdc::kernel_name(hdc::resolve_kernel(m->kernel()));
      std::fprintf(stderr, "hdc-bench: %s E=%d: %d C++ ticks...\n", r.model.c_str(), e, ticks);
      r.cpp = time_controller(m, e, warmup, ticks, &r.controller_bytes, &r.calls_per_tick);
      r.model_bytes = m->memory_bytes();
      if (mlp) {
        r.weight_bytes_per_tick = m->mlp().forward_bytes();
        r.macs_per_tick = m->mlp().forward_macs();
      } else if (streaming) {
        r.weight_bytes_per_tick = m->dit().encode_bytes() + e * m->dit().decode_bytes();
        r.macs_per_tick = m->dit().encode_macs() + e * m->dit().decode_macs();
      } else {  // the mean over the ticks of a plan: one encode + steps decodes every `execute` ticks
        const int steps = m->calls_per_plan(), k = m->execute();
        r.weight_bytes_per_tick = (m->dit().encode_bytes() + steps * m->dit().decode_bytes()) / k;
        r.macs_per_tick = (m->dit().encode_macs() + steps * m->dit().decode_macs()) / k;
      }
      if (torch && !streaming)
        std::fprintf(stderr, "hdc-bench: %s: no PyTorch comparison for kind %s / sampler %s (streaming DiTs only)\n",
                     r.model.c_str(), r.kind.c_str(), r.sampler.c_str());
      if (torch && streaming) {
        std::fprintf(stderr, "hdc-bench: %s E=%d: %d PyTorch eager ticks...\n", r.model.c_str(), e, torch_ticks);
        const std::string cmd = python + " " + script.string() + " --model '" + path + "' --evals " +
                                std::to_string(e) + " --ticks " + std::to_string(torch_ticks) + " --warmup " +
                                std::to_string(std::min(warmup, 100));
        FILE* pipe = popen(cmd.c_str(), "r");
        std::string out;
        if (pipe) {
          char buf[4096];
          size_t k;
          while ((k = std::fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, k);
          const int rc = pclose(pipe);
          if (rc == 0) {
            try {
              const json j = json::parse(out);
              r.torch_tick = from_json(j.at("tick"));
              r.torch_net = from_json(j.at("network"));
              r.has_torch = true;
            } catch (const std::exception& ex) {
              std::fprintf(stderr, "hdc-bench: cannot read the PyTorch result (%s); continuing without it\n", ex.what());
            }
          } else {
            std::fprintf(stderr, "hdc-bench: %s failed (exit %d); continuing without PyTorch\n", cmd.c_str(), rc);
          }
        }
      }
      rows.push_back(r);
      bw_at_size.push_back(bw_model);
    }
  }
  const std::string load1 = loadavg();

  std::printf("hdc-bench: %d ticks after %d warm-up, one thread, kernel %s; load average %s -> %s\n", ticks, warmup,
              kernel_s.c_str(), load0.c_str(), load1.c_str());
  std::printf("one core: read %.1f GB/s (512 MB buffer); multiply-adds %.1f G/s (registers only, kernel %s)\n\n",
              bw_dram, mac_rate / 1e9, hdc::kernel_name(hdc::resolve_kernel(kernel)));
  std::printf("%-10s %2s %5s %9s | %8s %8s %8s %8s | %9s %10s %6s | %7s %6s %7s %5s | %6s %6s %4s | %8s %7s\n", "model",
              "E", "calls", "params", "p50 ms", "p99 ms", "p99.9 ms", "max ms", "torch net", "torch tick", "ratio", "MB/tick",
              "GB/s", "read ms", "%read", "MMAC", "mac ms", "%mac", "model MB", "ctrl KB");
  json jrows = json::array();
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    const double mb = r.weight_bytes_per_tick / 1e6;
    // ddpm / ddim: the bounds are per-tick means, so they compare with the mean tick (p50 is a
    // tick that does not plan); every other kind's ticks all do the same work.
    const bool chunk = r.sampler == "ddpm" || r.sampler == "ddim";
    const double t_ref = chunk ? r.cpp.mean : r.cpp.p50;
    const double achieved_gbs = r.weight_bytes_per_tick / (t_ref * 1e-3) / 1e9;
    const double bound_dram = r.weight_bytes_per_tick / (bw_dram * 1e9) * 1e3;
    const double read_ms = r.weight_bytes_per_tick / (bw_at_size[i] * 1e9) * 1e3;
    const double mac_ms = r.macs_per_tick / mac_rate * 1e3;
    char tn[32] = "-", tt[32] = "-", ratio[32] = "-";
    if (r.has_torch) {
      std::snprintf(tn, sizeof tn, "%.3f", r.torch_net.p50);
      std::snprintf(tt, sizeof tt, "%.3f", r.torch_tick.p50);
      std::snprintf(ratio, sizeof ratio, "%.1fx", r.torch_net.p50 / r.cpp.p50);
    }
    std::printf("%-10s %2d %5.2f %9lld | %8.3f %8.3f %8.3f %8.3f | %9s %10s %6s | %7.2f %6.1f %7.3f %4.0f%% | %6.1f %6.3f %3.0f%% | "
                "%8.2f %7.1f\n",
                r.model.c_str(), r.evals, r.calls_per_tick, static_cast<long long>(r.params), r.cpp.p50, r.cpp.p99, r.cpp.p999, r.cpp.max,
                tn, tt, ratio, mb, achieved_gbs, read_ms, 100 * read_ms / t_ref, r.macs_per_tick / 1e6, mac_ms,
                100 * mac_ms / t_ref, r.model_bytes / 1e6, r.controller_bytes / 1e3);
    json jr = {{"model", r.model}, {"kind", r.kind}, {"sampler", r.sampler}, {"evals_per_tick", r.evals},
               {"denoiser_calls_per_tick", r.calls_per_tick}, {"num_params", r.params}, {"kernel", r.kernel},
               {"cpp", stats_json(r.cpp)}, {"weight_bytes_per_tick", r.weight_bytes_per_tick},
               {"achieved_gbs_at_p50", achieved_gbs}, {"bound_ms_dram", bound_dram},
               {"read_bandwidth_gbs_at_model_size", bw_at_size[i]}, {"read_bound_ms", read_ms},
               {"read_bound_fraction_of_p50", read_ms / t_ref}, {"macs_per_tick", r.macs_per_tick},
               {"mac_bound_ms", mac_ms}, {"mac_bound_fraction_of_p50", mac_ms / t_ref},
               {"model_bytes", r.model_bytes}, {"controller_bytes", r.controller_bytes}};
    if (r.has_torch) {
      jr["torch_network"] = stats_json(r.torch_net);
      jr["torch_tick"] = stats_json(r.torch_tick);
      jr["speedup_p50_vs_torch_network"] = r.torch_net.p50 / r.cpp.p50;
    }
    jrows.push_back(jr);
  }
  std::printf("\nE = evals per tick of a streaming model (0: not streaming); calls = measured denoiser calls per "
              "tick (mean; ddpm / ddim plan every `execute` ticks, so their p50 is a non-planning tick and p99 the "
              "planning one, and their GB/s, %%read and %%mac (JSON: *_p50) use the mean tick; an MLP has none).\n");
  std::printf("torch net = PyTorch eager encode + E decodes (no_grad, 1 thread), p50 over %d ticks; torch tick = "
              "the full reference streaming tick (hdc_training.streaming); ratio = torch net p50 / C++ p50.\n"
              "MB/tick = weight bytes a tick reads; GB/s = MB/tick / p50; read ms = MB/tick / the median streaming read "
              "of a buffer the arena's size (what the caches give), %%read = read ms / p50; MMAC = multiply-adds of the "
              "linear layers per tick, mac ms = MMAC / the register-only rate, %%mac = mac ms / p50.\n",
              torch_ticks);
  if (!json_out.empty()) {
    json j = {{"ticks", ticks}, {"warmup", warmup}, {"torch_ticks", torch_ticks}, {"load_average_start", load0},
              {"load_average_end", load1}, {"read_bandwidth_gbs_dram", bw_dram}, {"mac_rate_per_s", mac_rate},
              {"rows", jrows}};
    std::ofstream f(json_out);
    f << j.dump(2) << "\n";
    if (!f) fail("cannot write " + json_out);
  }
  if (!dir.empty() && keep.empty()) fs::remove_all(dir);
  return hdc::cli::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  hdc::cli::Args args("hdc-bench",
                      "Control-tick latency of hdc::Controller (one thread) beside PyTorch eager on the same weights, "
                      "model and controller memory and the memory-bandwidth bound.",
                      options());
  BenchRun r;
  return hdc::cli::run_main(args, argc, argv, [&] { r = parse_run(args); }, [&] { return run(r); });
}
