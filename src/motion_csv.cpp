// Motion files (hdc/motion.h): the LAFAN1 H1 CSV reader/writer and the control-rate resampler.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

#include "hdc/checked.h"
#include "hdc/error.h"
#include "hdc/input_file.h"
#include "hdc/motion.h"

namespace hdc {
namespace {

std::string where(const std::string& path, int line, int column) {
  return path + ":" + std::to_string(line) + ": column " + std::to_string(column);
}

std::string num_text(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

// |v| <= bound for column `col` (1-based) of a 7 + num_joints row: what it is and its bound. The
// quaternion (columns 4-7) has none here: its norm must be 1 within 1e-3 (checked per row).
struct ColumnRange {
  const char* what;
  double bound;
};
ColumnRange column_range(int col) {
  if (col <= 3) return {"root position [m]", kMaxMotionPosition};
  if (col <= 7) return {"quaternion component", std::numeric_limits<double>::infinity()};
  return {"joint angle [rad]", kMaxMotionJoint};
}

// The range check a clip built in code gets too (ReferenceMotion): names the frame.
void check_clip_values(const MotionClip& clip) {
  const auto fail = [](int f, const char* what, double v, double bound) {
    throw Error(Status::Format, "motion frame " + std::to_string(f) + ": " + what + " " + num_text(v) +
                                    " is outside [" + num_text(-bound) + ", " + num_text(bound) + "]");
  };
  for (int f = 0; f < clip.num_frames(); ++f) {
    const auto uf = static_cast<std::size_t>(f);
    for (int i = 0; i < 3; ++i)
      if (!(std::abs(clip.root_pos[uf][i]) <= kMaxMotionPosition))
        fail(f, "root position [m]", clip.root_pos[uf][i], kMaxMotionPosition);
    const Eigen::Vector4d qc = clip.root_quat[uf].coeffs();
    if (!qc.allFinite() || std::abs(qc.norm() - 1.0) > 1e-3)
      throw Error(Status::Format, "motion frame " + std::to_string(f) + ": root quaternion is not unit");
    for (Eigen::Index j = 0; j < clip.q.rows(); ++j)
      if (!(std::abs(clip.q(j, f)) <= kMaxMotionJoint)) fail(f, "joint angle [rad]", clip.q(j, f), kMaxMotionJoint);
  }
}

}  // namespace

MotionClip read_motion_csv(const std::string& path, int num_joints, double fps) {
  std::istringstream in(read_input_file(path, "motion file", kMaxMotionFileBytes));
  return parse_motion_csv(in, path, num_joints, fps);
}

MotionClip parse_motion_csv(std::istream& in, const std::string& path, int num_joints, double fps) {
  if (!(fps >= 1 && fps <= 10000)) throw Error(Status::InvalidArgument, path + ": fps must be in [1, 10000]");
  if (num_joints < 0) throw Error(Status::InvalidArgument, path + ": num_joints must be >= 0");
  const int cols = 7 + num_joints;
  MotionClip clip;
  clip.fps = fps;
  std::vector<double> row(static_cast<std::size_t>(cols));
  std::vector<std::vector<double>> joints;
  std::string text;
  int line_no = 0;
  while (std::getline(in, text)) {
    ++line_no;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (text.find_first_not_of(" \t") == std::string::npos) continue;  // blank lines (e.g. at the end)
    // Split on commas; parse each field completely.
    int col = 0;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = text.find(',', start);
      const std::string field = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      ++col;
      if (col <= cols) {
        const char* b = field.c_str();
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(b, &end);
        while (end && (*end == ' ' || *end == '\t')) ++end;
        if (end == b || *end != '\0')
          throw Error(Status::Format, where(path, line_no, col) + ": '" + field + "' is not a number");
        if (!std::isfinite(v))
          throw Error(Status::NonFinite, where(path, line_no, col) + ": non-finite value '" + field + "'");
        const ColumnRange range = column_range(col);
        if (!(std::abs(v) <= range.bound))
          throw Error(Status::Format, where(path, line_no, col) + ": " + range.what + " " + field + " is outside [" +
                                          num_text(-range.bound) + ", " + num_text(range.bound) + "]");
        row[static_cast<std::size_t>(col - 1)] = v;
      }
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (col != cols)
      throw Error(Status::Shape, path + ":" + std::to_string(line_no) + ": " + std::to_string(col) +
                                     " columns, expected " + std::to_string(cols) +
                                     " (x, y, z, qx, qy, qz, qw, " + std::to_string(num_joints) + " joints)");
    // CSV quaternions are x,y,z,w (columns 4-7).
    Eigen::Quaterniond quat(row[6], row[3], row[4], row[5]);
    const double norm = quat.norm();
    if (norm < 1e-9)
      throw Error(Status::Format, where(path, line_no, 4) + ": zero quaternion (columns 4-7, x y z w)");
    if (!(std::abs(norm - 1.0) <= 1e-3))  // also an overflowing norm (a component of 1e308)
      throw Error(Status::Format, where(path, line_no, 4) + ": quaternion norm " + std::to_string(norm) +
                                      " is not 1 (columns 4-7, x y z w)");
    quat.coeffs() /= norm;
    clip.root_pos.emplace_back(row[0], row[1], row[2]);
    clip.root_quat.push_back(quat);
    joints.emplace_back(row.begin() + 7, row.end());
  }
  if (clip.root_pos.empty()) throw Error(Status::Format, path + ": no frames");
  clip.q.resize(num_joints, clip.num_frames());
  for (int f = 0; f < clip.num_frames(); ++f)
    for (int j = 0; j < num_joints; ++j) clip.q(j, f) = joints[static_cast<std::size_t>(f)][static_cast<std::size_t>(j)];
  return clip;
}

void write_motion_csv(const std::string& path, const MotionClip& clip) {
  const int n = clip.num_frames();
  if (static_cast<int>(clip.root_quat.size()) != n || clip.q.cols() != n)
    throw Error(Status::Shape, path + ": clip has inconsistent frame counts");
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw Error(Status::IO, path + ": cannot open for writing");
  out << std::setprecision(std::numeric_limits<double>::max_digits10);
  for (int f = 0; f < n; ++f) {
    const Eigen::Vector3d& p = clip.root_pos[static_cast<std::size_t>(f)];
    const Eigen::Quaterniond& r = clip.root_quat[static_cast<std::size_t>(f)];
    out << p.x() << ',' << p.y() << ',' << p.z() << ',' << r.x() << ',' << r.y() << ',' << r.z() << ',' << r.w();
    for (Eigen::Index j = 0; j < clip.q.rows(); ++j) out << ',' << clip.q(j, f);
    out << '\n';
  }
  out.flush();
  if (!out) throw Error(Status::IO, path + ": write failed");
}

ReferenceMotion ReferenceMotion::load_csv(const std::string& path, std::shared_ptr<const RobotModel> model,
                                          double fps) {
  const double dt = model->spec().control_dt;
  const int nj = model->num_joints();
  return ReferenceMotion(read_motion_csv(path, nj, fps), std::move(model), dt);
}

MotionSample ReferenceMotion::make_sample() const {
  MotionSample s;
  const int nj = model_->num_joints();
  const int nb = model_->num_bodies(BodySet::Full);
  s.q = Eigen::VectorXd::Zero(nj);
  s.qd = Eigen::VectorXd::Zero(nj);
  s.body_pos = Eigen::Matrix3Xd::Zero(3, nb);
  s.body_vel = Eigen::Matrix3Xd::Zero(3, nb);
  return s;
}

ReferenceMotion::ReferenceMotion(const MotionClip& clip, std::shared_ptr<const RobotModel> model, double control_dt)
    : model_(std::move(model)), dt_(control_dt) {
  if (!model_) throw Error(Status::InvalidArgument, "ReferenceMotion: no robot model");
  if (!(control_dt > 0) || !std::isfinite(control_dt))
    throw Error(Status::InvalidArgument, "ReferenceMotion: control_dt must be positive");
  const int n = clip.num_frames();
  if (n == 0) throw Error(Status::InvalidArgument, "ReferenceMotion: clip has no frames");
  if (clip.q.rows() != model_->num_joints() || clip.q.cols() != n || static_cast<int>(clip.root_quat.size()) != n)
    throw Error(Status::Shape, "ReferenceMotion: clip has " + std::to_string(clip.q.rows()) + " joints x " +
                                   std::to_string(clip.q.cols()) + " frames, robot has " +
                                   std::to_string(model_->num_joints()) + " joints");
  if (!(clip.fps > 0) || !std::isfinite(clip.fps)) throw Error(Status::InvalidArgument, "ReferenceMotion: fps must be positive");
  check_clip_values(clip);
  if (!(clip.duration() <= kMaxMotionSeconds))
    throw Error(Status::Format, "ReferenceMotion: duration " + num_text(clip.duration()) + " s is outside [0, " +
                                    num_text(kMaxMotionSeconds) + "] s");
  const int count = checked_int<int>(std::floor(clip.duration() / dt_ + 1e-9) + 1, "ReferenceMotion: control frames", 1,
                                     std::numeric_limits<int>::max(), Status::Format);
  Kinematics kin(model_);
  frames_.assign(static_cast<std::size_t>(count), make_sample());
  for (int k = 0; k < count; ++k) {
    MotionSample& s = frames_[static_cast<std::size_t>(k)];
    s.time = k * dt_;
    const double u = std::min(s.time * clip.fps, static_cast<double>(n - 1));
    const int i0 = std::min(static_cast<int>(std::floor(u)), n - 1);
    const int i1 = std::min(i0 + 1, n - 1);
    const double a = u - i0;
    const auto u0 = static_cast<std::size_t>(i0), u1 = static_cast<std::size_t>(i1);
    s.root_pos = (1 - a) * clip.root_pos[u0] + a * clip.root_pos[u1];
    s.root_quat = clip.root_quat[u0].slerp(a, clip.root_quat[u1]).normalized();
    s.q = (1 - a) * clip.q.col(i0) + a * clip.q.col(i1);
    kin.forward(s.root_pos, s.root_quat, s.q);
    kin.body_positions(BodySet::Full, s.body_pos);
  }
  // Central differences inside, one-sided at the ends (zero for a single frame).
  for (int k = 0; k < count; ++k) {
    const int a = std::max(k - 1, 0), b = std::min(k + 1, count - 1);
    MotionSample& s = frames_[static_cast<std::size_t>(k)];
    if (a == b) continue;
    const MotionSample& fa = frames_[static_cast<std::size_t>(a)];
    const MotionSample& fb = frames_[static_cast<std::size_t>(b)];
    const double h = (b - a) * dt_;
    s.body_vel = (fb.body_pos - fa.body_pos) / h;
    s.root_lin_vel = (fb.root_pos - fa.root_pos) / h;
    s.qd = (fb.q - fa.q) / h;
    const Eigen::AngleAxisd d(fb.root_quat * fa.root_quat.conjugate());
    s.root_ang_vel = d.axis() * (d.angle() > M_PI ? d.angle() - 2 * M_PI : d.angle()) / h;
  }
}

void ReferenceMotion::sample(double t, MotionSample& out) const noexcept {
  const double tc = std::isfinite(t) ? std::min(std::max(t, 0.0), duration()) : 0.0;
  const double u = tc / dt_;
  const int k0 = std::min(static_cast<int>(std::floor(u)), num_frames() - 1);
  const int k1 = std::min(k0 + 1, num_frames() - 1);
  const double a = u - k0;
  const MotionSample& f0 = frames_[static_cast<std::size_t>(k0)];
  const MotionSample& f1 = frames_[static_cast<std::size_t>(k1)];
  out.time = tc;
  out.root_pos = (1 - a) * f0.root_pos + a * f1.root_pos;
  out.root_quat = f0.root_quat.slerp(a, f1.root_quat).normalized();
  out.root_lin_vel = (1 - a) * f0.root_lin_vel + a * f1.root_lin_vel;
  out.root_ang_vel = (1 - a) * f0.root_ang_vel + a * f1.root_ang_vel;
  out.q.noalias() = (1 - a) * f0.q + a * f1.q;
  out.qd.noalias() = (1 - a) * f0.qd + a * f1.qd;
  out.body_pos.noalias() = (1 - a) * f0.body_pos + a * f1.body_pos;
  out.body_vel.noalias() = (1 - a) * f0.body_vel + a * f1.body_vel;
}

}  // namespace hdc
