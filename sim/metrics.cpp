#include "metrics.h"

#include <cmath>
#include <limits>

#include "hdc/error.h"

namespace hdc::sim {

namespace {
double ratio(double s, long n) { return n > 0 ? s / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN(); }
}  // namespace

void MetricSums::add(const MetricSums& o) {
  g += o.g, l += o.l, n_pos += o.n_pos;
  vel += o.vel, n_vel += o.n_vel;
  acc += o.acc, n_acc += o.n_acc;
}
double MetricSums::mpjpe_g_mm() const { return ratio(g, n_pos); }
double MetricSums::mpjpe_mm() const { return ratio(l, n_pos); }
double MetricSums::vel_mm() const { return ratio(vel, n_vel); }
double MetricSums::acc_mm() const { return ratio(acc, n_acc); }

MotionScorer::MotionScorer(int num_bodies, MetricThresholds thresholds) : nb_(num_bodies), th_(thresholds) {
  if (num_bodies < 1 || th_.root_index < 0 || th_.root_index >= num_bodies)
    throw Error(Status::InvalidArgument, "MotionScorer: need >= 1 body and a root index inside the set");
  for (auto& m : p_) m = Eigen::Matrix3Xd::Zero(3, nb_);
  for (auto& m : r_) m = Eigen::Matrix3Xd::Zero(3, nb_);
}

void MotionScorer::reset(const std::string& name, int total_frames) {
  result_ = MotionResult{};
  result_.name = name;
  result_.total_frames = total_frames;
  count_ = 0;
  last_mean_distance_ = 0;
}

bool MotionScorer::add_frame(const Eigen::Ref<const Eigen::Matrix3Xd>& robot, const Eigen::Ref<const Eigen::Matrix3Xd>& ref) {
  if (failed()) return false;
  if (robot.cols() != nb_ || ref.cols() != nb_)
    throw Error(Status::Shape, "MotionScorer: frame has " + std::to_string(robot.cols()) + "/" +
                                   std::to_string(ref.cols()) + " bodies, need " + std::to_string(nb_));
  if (!robot.allFinite()) {  // a blown-up simulation: failed, nothing scored
    result_.fail_frame = count_;
    return false;
  }
  const int cur = count_ % 3;
  p_[cur] = robot;
  r_[cur] = ref;
  MetricSums& s = result_.sums;
  const int root = th_.root_index;
  double dist = 0;
  for (int j = 0; j < nb_; ++j) {
    const double dg = (robot.col(j) - ref.col(j)).norm();
    dist += dg;
    s.g += 1000.0 * dg;
    s.l += 1000.0 * ((robot.col(j) - robot.col(root)) - (ref.col(j) - ref.col(root))).norm();
  }
  s.n_pos += nb_;
  if (count_ >= 1) {  // velocity of the step (t−1 → t)
    const int prev = (count_ - 1) % 3;
    double v = 0;
    for (int j = 0; j < nb_; ++j) v += ((p_[cur].col(j) - p_[prev].col(j)) - (r_[cur].col(j) - r_[prev].col(j))).norm();
    s.vel += 1000.0 * v / nb_;
    ++s.n_vel;
  }
  if (count_ >= 2) {  // acceleration at t−1
    const int prev = (count_ - 1) % 3, prev2 = (count_ - 2) % 3;
    double a = 0;
    for (int j = 0; j < nb_; ++j)
      a += ((p_[prev2].col(j) - 2 * p_[prev].col(j) + p_[cur].col(j)) -
            (r_[prev2].col(j) - 2 * r_[prev].col(j) + r_[cur].col(j)))
               .norm();
    s.acc += 1000.0 * a / nb_;
    ++s.n_acc;
  }
  ++count_;
  ++result_.frames;
  last_mean_distance_ = dist / nb_;
  if (!(last_mean_distance_ <= th_.max_mean_distance) || !(robot(2, root) >= th_.min_pelvis_height)) {
    result_.fail_frame = count_ - 1;
    return false;
  }
  return true;
}

void MotionScorer::fail_now() noexcept {
  if (!failed()) result_.fail_frame = count_ > 0 ? count_ - 1 : 0;
}

const MotionResult& MotionScorer::finish() {
  result_.success = !failed() && result_.frames == result_.total_frames && result_.total_frames > 0;
  return result_;
}

PooledMetrics pool(const std::vector<MotionResult>& results) {
  PooledMetrics p;
  p.motions = static_cast<int>(results.size());
  for (const auto& r : results) {
    p.all.add(r.sums);
    if (r.success) {
      ++p.successes;
      p.succ.add(r.sums);
    }
  }
  p.success_rate = p.motions ? static_cast<double>(p.successes) / p.motions : 0.0;
  return p;
}

}  // namespace hdc::sim
