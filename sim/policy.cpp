#include "policy.h"

namespace hdc::sim {

Status ReferencePdPolicy::act(const RobotState&, double t, Eigen::Ref<Eigen::VectorXd> targets) {
  if (!bound()) return Status::State;
  ref().sample(aim_time(t), sample_);
  if (sample_.q.size() != targets.size()) return Status::Shape;
  targets = sample_.q;
  return Status::Ok;
}

}  // namespace hdc::sim
