// Deployment loop step and the fake robot (transport.h).
#include "transport.h"

#include <cstring>

namespace hdc::h1 {

bool step_once(Transport& transport, H1Adapter& adapter, double now, LowState& state_buf, LowCmd& cmd_buf,
               TickReport& report) noexcept {
  double stamp = 0.0;
  if (!transport.receive(state_buf, stamp)) return false;
  report = adapter.tick(state_buf, stamp, now, cmd_buf);
  // A failed send shows up on the robot's side; our watchdog is on the incoming state.
  transport.send(cmd_buf);
  return true;
}

void FakeRobot::clear() {
  std::memset(&state_, 0, sizeof state_);
  std::memset(&last_cmd, 0, sizeof last_cmd);
}

bool FakeRobot::receive(LowState& state, double& stamp) {
  if (!have_state_) return false;
  state = state_;
  stamp = stamp_;
  return true;
}

bool FakeRobot::send(const LowCmd& cmd) {
  ++commands;
  if (low_cmd_crc(cmd) != cmd.crc) {
    ++bad_crc;
    return false;  // the robot drops commands with a wrong CRC
  }
  last_cmd = cmd;
  have_cmd_ = true;
  return true;
}

void FakeRobot::advance(double dt, double now) {
  const int steps = dt > 0.0 ? static_cast<int>(dt / 0.001 + 0.5) : 0;
  const double h = steps > 0 ? dt / steps : 0.0;
  for (int s = 0; s < steps && have_cmd_; ++s) {
    for (int m = 0; m < kNumMotors; ++m) {
      const MotorCmd& c = last_cmd.motor_cmd[m];
      double tau = c.tau;
      if (c.kp != 0.0f) tau += c.kp * (c.q - q[m]);
      if (c.dq != kVelStop) tau += c.kd * (c.dq - dq[m]);
      dq[m] = static_cast<float>(dq[m] + h * tau / inertia_);
      q[m] = static_cast<float>(q[m] + h * dq[m]);
    }
  }
  if (frozen) return;
  for (int m = 0; m < kNumMotors; ++m) {
    state_.motor_state[m].q = q[m];
    state_.motor_state[m].dq = dq[m];
  }
  state_.imu_state.quaternion[0] = static_cast<float>(imu_quat.w());
  state_.imu_state.quaternion[1] = static_cast<float>(imu_quat.x());
  state_.imu_state.quaternion[2] = static_cast<float>(imu_quat.y());
  state_.imu_state.quaternion[3] = static_cast<float>(imu_quat.z());
  ++state_.tick;
  stamp_ = now;
  have_state_ = true;
}

}  // namespace hdc::h1
