// Loader of the robot spec JSON (hdc/robot.h). Every error names the file and the field.
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "hdc/checked.h"
#include "hdc/error.h"
#include "hdc/input_file.h"
#include "hdc/robot.h"
#include "json_dom.h"

namespace hdc {
namespace {

using nlohmann::json;

// Value ranges of the spec's numbers (docs/reliability.md, "Value ranges"): generous for any
// humanoid, but finite and small enough that no product or reciprocal overflows downstream.
constexpr double kMaxPosition = 1e3;      // home_root_pos [m]
constexpr double kMaxOffset = 10.0;       // extended body offsets, sole offset [m]
constexpr double kMaxJointLimit = 2 * M_PI;  // |lower|, |upper| [rad]
constexpr double kMaxVelocity = 1e3;      // joint velocity limit [rad/s]
constexpr double kMaxEffort = 1e4;        // joint effort limit [N m]
constexpr double kMaxKp = 1e5, kMaxKd = 1e4;
constexpr double kMinDt = 1e-5, kMaxDt = 1.0;  // sim_dt, control_dt [s]
constexpr int kMaxMotors = 1024;          // sdk.num_motors

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw Error(Status::Format, source_ + ": " + field + ": " + what);
  }
  const json& member(const json& obj, const std::string& field, const char* key) const {
    if (!obj.is_object()) fail(field, "expected an object");
    auto it = obj.find(key);
    if (it == obj.end()) fail(field + "." + key, "missing");
    return *it;
  }
  // A finite number in [lo, hi] (docs/reliability.md, "Value ranges"); the message gives the range.
  double number(const json& obj, const std::string& field, const char* key, double lo, double hi) const {
    const json& v = member(obj, field, key);
    if (!v.is_number()) fail(field + "." + key, "expected a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(field + "." + key, "not finite");
    if (!(d >= lo && d <= hi)) fail(field + "." + key, num_text(d) + " is outside [" + num_text(lo) + ", " + num_text(hi) + "]");
    return d;
  }
  // An integer in [lo, hi], read as the JSON's 64-bit value and narrowed by checked_int: a value
  // beyond int (4294967305) is an error, not its low 32 bits.
  int integer(const json& v, const std::string& name, int lo, int hi) const {
    if (!v.is_number_integer()) fail(name, "expected an integer");
    try {
      return v.is_number_unsigned() ? checked_int<int>(v.get<uint64_t>(), name.c_str(), lo, hi, Status::Format)
                                    : checked_int<int>(v.get<int64_t>(), name.c_str(), lo, hi, Status::Format);
    } catch (const Error& e) {
      throw Error(Status::Format, source_ + ": " + e.what());
    }
  }
  int integer(const json& obj, const std::string& field, const char* key, int lo, int hi) const {
    return integer(member(obj, field, key), field + "." + key, lo, hi);
  }
  static std::string num_text(double v) {
    std::ostringstream os;
    os << v;
    return os.str();
  }
  bool boolean(const json& obj, const std::string& field, const char* key) const {
    const json& v = member(obj, field, key);
    if (!v.is_boolean()) fail(field + "." + key, "expected true or false");
    return v.get<bool>();
  }
  std::string string(const json& obj, const std::string& field, const char* key) const {
    const json& v = member(obj, field, key);
    if (!v.is_string() || v.get<std::string>().empty()) fail(field + "." + key, "expected a non-empty string");
    return v.get<std::string>();
  }
  // n finite numbers, each with |value| <= bound.
  Eigen::VectorXd vector(const json& obj, const std::string& field, const char* key, int n, double bound) const {
    const json& v = member(obj, field, key);
    if (!v.is_array() || static_cast<int>(v.size()) != n)
      fail(field + "." + key, "expected an array of " + std::to_string(n) + " numbers");
    Eigen::VectorXd out(n);
    for (int i = 0; i < n; ++i) {
      const std::string f = field + "." + key + "[" + std::to_string(i) + "]";
      if (!v[i].is_number() || !std::isfinite(v[i].get<double>())) fail(f, "expected a finite number");
      out[i] = v[i].get<double>();
      if (!(std::abs(out[i]) <= bound))
        fail(f, num_text(out[i]) + " is outside [" + num_text(-bound) + ", " + num_text(bound) + "]");
    }
    return out;
  }
  std::vector<std::string> names(const json& obj, const std::string& field, const char* key) const {
    const json& v = member(obj, field, key);
    if (!v.is_array() || v.empty()) fail(field + "." + key, "expected a non-empty array of names");
    std::vector<std::string> out;
    std::set<std::string> seen;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string f = field + "." + key + "[" + std::to_string(i) + "]";
      if (!v[i].is_string() || v[i].get<std::string>().empty()) fail(f, "expected a non-empty string");
      if (!seen.insert(v[i].get<std::string>()).second) fail(f, "duplicate name '" + v[i].get<std::string>() + "'");
      out.push_back(v[i].get<std::string>());
    }
    return out;
  }

 private:
  std::string source_;
};

}  // namespace

RobotSpec RobotSpec::load(const std::string& path) {
  const std::string text = read_input_file(path, "robot spec", kMaxJsonFileBytes);
  const auto slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? std::string(".") : path.substr(0, slash);
  RobotSpec spec = parse(text, path, dir);
  return spec;
}

RobotSpec RobotSpec::parse(const std::string& text, const std::string& source, const std::string& base_dir) {
  const std::string src = source.empty() ? std::string("<robot spec>") : source;
  Reader r(src);
  // The JSON intake: not valid JSON, nesting deeper than kMaxJsonDepth and duplicate keys at any level
  // ("h1.json: duplicate key \"kp\" in \"joints[3]\" at byte 812") are Format errors.
  json doc = parse_json(text, src);
  if (!doc.is_object()) r.fail("(top level)", "expected an object");

  RobotSpec s;
  s.source = source;
  s.robot = r.string(doc, "", "robot");
  const std::string urdf = r.string(doc, "", "urdf");
  s.urdf_path = (urdf[0] == '/' || base_dir.empty()) ? urdf : base_dir + "/" + urdf;
  s.root_body = r.string(doc, "", "root_body");
  s.imu_body = r.string(doc, "", "imu_body");
  s.control_dt = r.number(doc, "", "control_dt", kMinDt, kMaxDt);
  s.sim_dt = r.number(doc, "", "sim_dt", kMinDt, kMaxDt);
  if (!(s.sim_dt > 0) || !(s.control_dt >= s.sim_dt)) r.fail("sim_dt/control_dt", "need 0 < sim_dt <= control_dt");
  s.home_root_pos = r.vector(doc, "", "home_root_pos", 3, kMaxPosition);
  const Eigen::VectorXd hq = r.vector(doc, "", "home_root_quat_wxyz", 4, 2.0);
  if (std::abs(hq.norm() - 1.0) > 1e-6) r.fail(".home_root_quat_wxyz", "not a unit quaternion");
  s.home_root_quat = Eigen::Quaterniond(hq[0], hq[1], hq[2], hq[3]);

  if (doc.contains("sdk")) s.sdk_num_motors = r.integer(doc["sdk"], ".sdk", "num_motors", 0, kMaxMotors);
  if (doc.contains("sdk") && doc["sdk"].contains("unused_motors")) {
    const json& u = doc["sdk"]["unused_motors"];
    if (!u.is_array()) r.fail(".sdk.unused_motors", "expected an array of motor indices");
    for (std::size_t i = 0; i < u.size(); ++i) {
      const std::string f = ".sdk.unused_motors[" + std::to_string(i) + "]";
      if (s.sdk_num_motors == 0) r.fail(f, "expected a motor index in [0, sdk.num_motors = 0)");
      s.sdk_unused_motors.push_back(r.integer(u[i], f, 0, s.sdk_num_motors - 1));
    }
  }

  const json& joints = r.member(doc, "", "joints");
  if (!joints.is_array() || joints.empty()) r.fail(".joints", "expected a non-empty array");
  std::set<std::string> joint_names;
  std::set<int> motors;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::string f = ".joints[" + std::to_string(i) + "]";
    const json& j = joints[i];
    JointSpec js;
    js.name = r.string(j, f, "name");
    if (!joint_names.insert(js.name).second) r.fail(f + ".name", "duplicate joint '" + js.name + "'");
    js.lower = r.number(j, f, "lower", -kMaxJointLimit, kMaxJointLimit);
    js.upper = r.number(j, f, "upper", -kMaxJointLimit, kMaxJointLimit);
    js.velocity = r.number(j, f, "velocity", -kMaxVelocity, kMaxVelocity);
    js.effort = r.number(j, f, "effort", -kMaxEffort, kMaxEffort);
    js.kp = r.number(j, f, "kp", -kMaxKp, kMaxKp);
    js.kd = r.number(j, f, "kd", -kMaxKd, kMaxKd);
    js.home = r.number(j, f, "home", -kMaxJointLimit, kMaxJointLimit);
    if (!(js.lower < js.upper)) r.fail(f, "lower must be below upper");
    if (!(js.velocity > 0) || !(js.effort > 0)) r.fail(f, "velocity and effort limits must be positive");
    if (js.kp < 0 || js.kd < 0) r.fail(f, "kp and kd must be >= 0");
    if (js.home < js.lower || js.home > js.upper) r.fail(f + ".home", "outside [lower, upper]");
    if (j.contains("sdk_motor")) {
      if (s.sdk_num_motors == 0) r.fail(f + ".sdk_motor", "outside [0, sdk.num_motors = 0)");
      js.sdk_motor = r.integer(j, f, "sdk_motor", 0, s.sdk_num_motors - 1);
      if (!motors.insert(js.sdk_motor).second) r.fail(f + ".sdk_motor", "motor used twice");
      for (int u : s.sdk_unused_motors)
        if (u == js.sdk_motor) r.fail(f + ".sdk_motor", "motor " + std::to_string(u) + " is listed in sdk.unused_motors");
    }
    if (j.contains("weak_motor")) js.weak_motor = r.boolean(j, f, "weak_motor");
    s.joints.push_back(js);
  }

  if (doc.contains("extended_bodies")) {
    const json& ext = doc["extended_bodies"];
    if (!ext.is_array()) r.fail(".extended_bodies", "expected an array");
    std::set<std::string> ext_names;
    for (std::size_t i = 0; i < ext.size(); ++i) {
      const std::string f = ".extended_bodies[" + std::to_string(i) + "]";
      ExtendedBodySpec e;
      e.name = r.string(ext[i], f, "name");
      if (!ext_names.insert(e.name).second) r.fail(f + ".name", "duplicate body '" + e.name + "'");
      e.parent = r.string(ext[i], f, "parent");
      e.offset = r.vector(ext[i], f, "offset", 3, kMaxOffset);
      s.extended_bodies.push_back(e);
    }
  }

  if (doc.contains("feet")) {
    const json& feet = doc["feet"];
    if (!feet.is_object()) r.fail(".feet", "expected an object");
    s.has_feet = true;
    s.feet.left = r.string(feet, ".feet", "left");
    s.feet.right = r.string(feet, ".feet", "right");
    if (s.feet.left == s.feet.right) r.fail(".feet.right", "the same link as feet.left");
    s.feet.sole_offset = r.vector(feet, ".feet", "sole_offset", 3, kMaxOffset);
  }

  const json& sets = r.member(doc, "", "body_sets");
  s.three_point = r.names(sets, ".body_sets", "3point");
  s.full = r.names(sets, ".body_sets", "full");
  return s;
}

int RobotSpec::joint_index(const std::string& name) const noexcept {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == name) return static_cast<int>(i);
  return -1;
}

namespace {
template <class F>
Eigen::VectorXd per_joint(const std::vector<JointSpec>& joints, F f) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(joints.size()));
  for (std::size_t i = 0; i < joints.size(); ++i) v[static_cast<Eigen::Index>(i)] = f(joints[i]);
  return v;
}
}  // namespace

Eigen::VectorXd RobotSpec::home_q() const { return per_joint(joints, [](const JointSpec& j) { return j.home; }); }
Eigen::VectorXd RobotSpec::kp() const { return per_joint(joints, [](const JointSpec& j) { return j.kp; }); }
Eigen::VectorXd RobotSpec::kd() const { return per_joint(joints, [](const JointSpec& j) { return j.kd; }); }
Eigen::VectorXd RobotSpec::effort_limit() const {
  return per_joint(joints, [](const JointSpec& j) { return j.effort; });
}

}  // namespace hdc
