#include "domain_randomization.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "hdc/error.h"
#include "parse_whole.h"

namespace hdc::sim {

Env parse_env(const std::string& name) {
  if (name == "clean") return Env::Clean;
  if (name == "dr") return Env::Dr;
  if (name == "dr_noise") return Env::DrNoise;
  throw Error(Status::InvalidArgument, "unknown env '" + name + "' (expected clean, dr or dr_noise)");
}

const char* env_name(Env env) noexcept {
  switch (env) {
    case Env::Clean: return "clean";
    case Env::Dr: return "dr";
    case Env::DrNoise: return "dr_noise";
  }
  return "unknown";
}

DrRanges DrRanges::eval() {
  DrRanges r;
  r.enabled = true;
  return r;
}

DrRanges DrRanges::data() {
  DrRanges r;
  r.enabled = true;
  r.latency_lo_s = 0.0;
  r.push_interval_s = 5.0;
  r.push_max_vel = 1.0;
  return r;
}

DrRanges DrRanges::with_terms(const std::string& which) const {
  DrRanges r = *this;
  if (which == "all") return r;
  if (which == "no-latency") {
    r.latency_lo_s = r.latency_hi_s = 0.0;
    return r;
  }
  if (which == "latency") {
    r.friction_lo = r.friction_hi = 1.0;
    r.com_offset = 0.0;
    r.mass_lo = r.mass_hi = 1.0;
    r.gain_lo = r.gain_hi = 1.0;
    r.torque_noise = 0.0;
    r.push_interval_s = 0.0;
    return r;
  }
  throw Error(Status::InvalidArgument, "--dr-terms '" + which + "' (expected all, latency or no-latency)");
}

namespace {
std::string num_text(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}
// The allowed range of each randomized quantity (docs/reliability.md, "Value ranges"), checked by
// validate() and, with the --dr-range term's own unit, by with_ranges().
struct DrLimit {
  const char* name;  // --dr-range NAME
  const char* what;
  double min, max;
};
constexpr DrLimit kDrRangeLimits[] = {
    {"friction", "friction scale", 0.0, 10.0},  {"mass", "mass scale", 1e-6, 100.0},
    {"gain", "kp/kd scale", 0.0, 10.0},         {"latency_ms", "latency [ms]", 0.0, 1000.0},
    {"com_offset", "COM offset [m]", 0.0, 0.5},
};
}  // namespace

DrRanges DrRanges::with_ranges(const std::string& spec) const {
  DrRanges r = *this;
  std::size_t start = 0;
  while (start <= spec.size()) {
    const std::size_t end = std::min(spec.find(',', start), spec.size());
    const std::string item = spec.substr(start, end - start);
    const std::size_t eq = item.find('='), colon = item.find(':', eq == std::string::npos ? 0 : eq);
    auto bad = [&](const std::string& why) {
      throw Error(Status::InvalidArgument, "--dr-range '" + item + "': " + why);
    };
    if (eq == std::string::npos || colon == std::string::npos) bad("expected NAME=LO:HI");
    const std::string name = item.substr(0, eq);
    double lo = 0, hi = 0;
    const auto stod = [](const std::string& v, std::size_t* n) { return std::stod(v, n); };
    if (!cli::parse_whole(item.substr(eq + 1, colon - eq - 1), stod, lo) || !cli::parse_whole(item.substr(colon + 1), stod, hi))
      bad("LO and HI must be numbers");
    if (!(std::isfinite(lo) && std::isfinite(hi) && lo <= hi)) bad("need finite LO <= HI");
    const DrLimit* limit = nullptr;
    for (const DrLimit& l : kDrRangeLimits)
      if (name == l.name) limit = &l;
    if (limit && !(lo >= limit->min && hi <= limit->max))
      bad(std::string(limit->what) + ": LO and HI must lie in [" + num_text(limit->min) + ", " + num_text(limit->max) + "]");
    if (name == "friction") {
      r.friction_lo = lo, r.friction_hi = hi;
    } else if (name == "mass") {
      r.mass_lo = lo, r.mass_hi = hi;
    } else if (name == "gain") {
      r.gain_lo = lo, r.gain_hi = hi;
    } else if (name == "latency_ms") {
      r.latency_lo_s = lo / 1000.0, r.latency_hi_s = hi / 1000.0;
    } else if (name == "com_offset") {
      if (lo != 0.0) bad("com_offset is U(-HI, HI) per axis: LO must be 0");
      r.com_offset = hi;
    } else {
      bad("unknown NAME (expected friction, mass, gain, latency_ms or com_offset)");
    }
    start = end + 1;
  }
  r.validate();
  return r;
}

namespace {
void check_range(const char* what, double lo, double hi, double min_lo, double max_hi) {
  if (!(std::isfinite(lo) && std::isfinite(hi)) || lo > hi || lo < min_lo || hi > max_hi)
    throw Error(Status::InvalidArgument, std::string("domain randomization: bad range for ") + what + " [" +
                                             num_text(lo) + ", " + num_text(hi) + "] (allowed: " + num_text(min_lo) +
                                             " <= lo <= hi <= " + num_text(max_hi) + ")");
}
}  // namespace

void DrRanges::validate() const {
  check_range("friction scale", friction_lo, friction_hi, 0.0, 10.0);
  check_range("COM offset", 0.0, com_offset, 0.0, 0.5);
  check_range("mass scale", mass_lo, mass_hi, 1e-6, 100.0);
  check_range("kp/kd scale", gain_lo, gain_hi, 0.0, 10.0);
  check_range("torque noise", 0.0, torque_noise, 0.0, 1.0);
  check_range("latency", latency_lo_s, latency_hi_s, 0.0, 1.0);  // s; also the observation term's range
  check_range("push interval", 0.0, push_interval_s, 0.0, 3600.0);
  check_range("push velocity", 0.0, push_max_vel, 0.0, 10.0);
  check_range("rough terrain height", 0.0, rough_height, 0.0, 1.0);
}

DrSample DrSample::nominal(int num_bodies, int num_joints) {
  DrSample s;
  s.mass_scale = Eigen::VectorXd::Ones(num_bodies);
  s.kp_scale = Eigen::VectorXd::Ones(num_joints);
  s.kd_scale = Eigen::VectorXd::Ones(num_joints);
  return s;
}

namespace {
// Six decimals (1e-6 of a scale, 1 µm, 1 µs) are all an analysis needs, at half the digits
// of a full double.
double r6(double v) { return std::round(v * 1e6) / 1e6; }
nlohmann::json vector_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(r6(v[i]));
  return a;
}
}  // namespace

nlohmann::json dr_sample_json(const DrSample& s) {
  return {{"friction_scale", r6(s.friction_scale)},
          {"com_offset", {r6(s.com_offset.x()), r6(s.com_offset.y()), r6(s.com_offset.z())}},
          {"mass_scale", vector_json(s.mass_scale)},
          {"kp_scale", vector_json(s.kp_scale)},
          {"kd_scale", vector_json(s.kd_scale)},
          {"torque_noise", r6(s.torque_noise)},
          {"latency_s", r6(s.latency_s)},
          {"push_interval_s", r6(s.push_interval_s)}};
}

DrSample sample_dr(const DrRanges& r, int num_bodies, int num_joints, double dt, Rng& rng) {
  DrSample s = DrSample::nominal(num_bodies, num_joints);
  if (!r.enabled) return s;
  r.validate();
  // Fixed draw order, so a seed always maps to the same sample.
  s.friction_scale = rng.uniform(r.friction_lo, r.friction_hi);
  for (int i = 0; i < 3; ++i) s.com_offset[i] = rng.uniform(-r.com_offset, r.com_offset);
  for (int b = 0; b < num_bodies; ++b) s.mass_scale[b] = rng.uniform(r.mass_lo, r.mass_hi);
  for (int j = 0; j < num_joints; ++j) s.kp_scale[j] = rng.uniform(r.gain_lo, r.gain_hi);
  for (int j = 0; j < num_joints; ++j) s.kd_scale[j] = rng.uniform(r.gain_lo, r.gain_hi);
  s.torque_noise = r.torque_noise;
  s.latency_s = rng.uniform(r.latency_lo_s, r.latency_hi_s);
  s.latency_steps = static_cast<int>(std::lround(s.latency_s / dt));
  s.push_interval_s = r.push_interval_s;
  s.push_max_vel = r.push_max_vel;
  return s;
}

}  // namespace hdc::sim
