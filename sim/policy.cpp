#include "policy.h"

namespace hdc::sim {

Status ReferencePdPolicy::act(Sim& sim, const ReferenceMotion& ref, int tick, Eigen::Ref<Eigen::VectorXd> targets) {
  ref.sample((tick + 1) * sim.control_dt(), sample_);
  if (sample_.q.size() != targets.size()) return Status::Shape;
  targets = sample_.q;
  return Status::Ok;
}

}  // namespace hdc::sim
