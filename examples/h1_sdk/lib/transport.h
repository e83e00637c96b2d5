// transport.h — how LowState comes in and LowCmd goes out. The adapter only sees this interface:
// the Unitree SDK2 (DDS) transport on the robot, FakeRobot in tests and dry runs, the MuJoCo
// transport in simulation tests.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "h1_adapter.h"
#include "h1_msgs.h"

namespace hdc::h1 {

class Transport {
 public:
  virtual ~Transport() = default;
  // The newest LowState and the monotonic time it was received. false: none has arrived yet.
  virtual bool receive(LowState& state, double& stamp) = 0;
  // Sends a sealed command. false: it could not be sent.
  virtual bool send(const LowCmd& cmd) = 0;
};

// One step of the deployment loop: newest state → adapter → command out. Before the first state
// arrives nothing is sent and the adapter is not ticked (returns false).
bool step_once(Transport& transport, H1Adapter& adapter, double now, LowState& state_buf, LowCmd& cmd_buf,
               TickReport& report) noexcept;

// A stand-in robot without dynamics coupling: every motor is a unit inertia driven by the SDK's
// motor law τ = kp (q_cmd − q) + kd (dq_cmd − dq) + tau, integrated at its own rate; the IMU
// reports a settable orientation. For tests and dry runs of the phases and the safety paths
// (faults are injected through the public fields). Checks each command's CRC.
class FakeRobot final : public Transport {
 public:
  explicit FakeRobot(double inertia = 0.5) : inertia_(inertia) { clear(); }

  bool receive(LowState& state, double& stamp) override;
  bool send(const LowCmd& cmd) override;
  // Advances the motors by dt (sub-stepped at 1 ms) under the last command; the new state is
  // stamped with `now`.
  void advance(double dt, double now);

  // Fault injection / inspection:
  Eigen::Quaterniond imu_quat = Eigen::Quaterniond::Identity();  // world orientation of the IMU
  bool frozen = false;    // stop publishing new states (watchdog test)
  float q[kNumMotors] = {}, dq[kNumMotors] = {};
  LowCmd last_cmd{};
  uint64_t commands = 0, bad_crc = 0;

 private:
  void clear();
  double inertia_;
  LowState state_{};
  double stamp_ = 0.0;
  bool have_state_ = false;
  bool have_cmd_ = false;
};

}  // namespace hdc::h1
