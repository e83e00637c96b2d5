// Unitree SDK2 transport (unitree_transport.h). Our plain structs are copied field by field into
// / out of the SDK's generated IDL classes; the SDK serializes them (CDR) onto the wire.
#include "unitree_transport.h"

#include <unitree/idl/go2/LowCmd_.hpp>
#include <unitree/idl/go2/LowState_.hpp>
#include <unitree/robot/b2/motion_switcher/motion_switcher_client.hpp>
#include <unitree/robot/channel/channel_factory.hpp>
#include <unitree/robot/channel/channel_publisher.hpp>
#include <unitree/robot/channel/channel_subscriber.hpp>

#include <chrono>
#include <cstring>
#include <thread>

#include "hdc/error.h"
#include "rt_loop.h"

namespace hdc::h1 {

namespace sdk = unitree_go::msg::dds_;

// Our CRC (and the SDK examples') is computed over the in-memory words of the command; both
// layouts must agree for the robot to accept it.
static_assert(sizeof(sdk::LowCmd_) == sizeof(LowCmd), "unitree_go LowCmd_ layout differs from h1_msgs.h");

namespace {

struct Stamped {
  LowState state;
  double stamp;
};

void from_sdk(const sdk::LowState_& in, LowState& out) {
  std::memset(&out, 0, sizeof out);
  for (int i = 0; i < 2; ++i) {
    out.head[i] = in.head()[i];
    out.sn[i] = in.sn()[i];
    out.version[i] = in.version()[i];
  }
  out.level_flag = in.level_flag();
  out.frame_reserve = in.frame_reserve();
  out.bandwidth = in.bandwidth();
  const auto& imu = in.imu_state();
  for (int i = 0; i < 4; ++i) out.imu_state.quaternion[i] = imu.quaternion()[i];
  for (int i = 0; i < 3; ++i) {
    out.imu_state.gyroscope[i] = imu.gyroscope()[i];
    out.imu_state.accelerometer[i] = imu.accelerometer()[i];
    out.imu_state.rpy[i] = imu.rpy()[i];
  }
  out.imu_state.temperature = static_cast<uint8_t>(imu.temperature());
  for (int m = 0; m < kNumMotors; ++m) {
    const auto& s = in.motor_state()[m];
    MotorState& o = out.motor_state[m];
    o.mode = s.mode();
    o.q = s.q();
    o.dq = s.dq();
    o.ddq = s.ddq();
    o.tau_est = s.tau_est();
    o.q_raw = s.q_raw();
    o.dq_raw = s.dq_raw();
    o.ddq_raw = s.ddq_raw();
    o.temperature = static_cast<uint8_t>(s.temperature());
    o.lost = s.lost();
    o.reserve[0] = s.reserve()[0];
    o.reserve[1] = s.reserve()[1];
  }
  for (int i = 0; i < 4; ++i) {
    out.foot_force[i] = in.foot_force()[i];
    out.foot_force_est[i] = in.foot_force_est()[i];
    out.fan_frequency[i] = in.fan_frequency()[i];
  }
  out.tick = in.tick();
  for (int i = 0; i < 40; ++i) out.wireless_remote[i] = in.wireless_remote()[i];
  out.bit_flag = in.bit_flag();
  out.adc_reel = in.adc_reel();
  out.power_v = in.power_v();
  out.power_a = in.power_a();
  out.reserve = in.reserve();
  out.crc = in.crc();
}

void to_sdk(const LowCmd& in, sdk::LowCmd_& out) {
  for (int i = 0; i < 2; ++i) {
    out.head()[i] = in.head[i];
    out.sn()[i] = in.sn[i];
    out.version()[i] = in.version[i];
    out.fan()[i] = in.fan[i];
  }
  out.level_flag() = in.level_flag;
  out.frame_reserve() = in.frame_reserve;
  out.bandwidth() = in.bandwidth;
  for (int m = 0; m < kNumMotors; ++m) {
    const MotorCmd& c = in.motor_cmd[m];
    auto& o = out.motor_cmd()[m];
    o.mode() = c.mode;
    o.q() = c.q;
    o.dq() = c.dq;
    o.tau() = c.tau;
    o.kp() = c.kp;
    o.kd() = c.kd;
    for (int i = 0; i < 3; ++i) o.reserve()[i] = c.reserve[i];
  }
  out.bms_cmd().off() = in.bms_cmd.off;
  for (int i = 0; i < 3; ++i) out.bms_cmd().reserve()[i] = in.bms_cmd.reserve[i];
  for (int i = 0; i < 40; ++i) out.wireless_remote()[i] = in.wireless_remote[i];
  for (int i = 0; i < 12; ++i) out.led()[i] = in.led[i];
  out.gpio() = in.gpio;
  out.reserve() = in.reserve;
  // As the SDK examples: CRC over the SDK object's own words (equal to in.crc when its padding
  // is zero, which value-initialisation gives).
  uint32_t words[sizeof(sdk::LowCmd_) / 4];
  std::memcpy(words, &out, sizeof words);
  out.crc() = crc32_words(words, sizeof(sdk::LowCmd_) / 4 - 1);
}

}  // namespace

struct UnitreeTransport::Impl {
  unitree::robot::ChannelPublisherPtr<sdk::LowCmd_> publisher;
  unitree::robot::ChannelSubscriberPtr<sdk::LowState_> subscriber;
  Mailbox<Stamped> mailbox;  // DDS receive thread → control thread
  Stamped latest{};
  bool have = false;
  sdk::LowCmd_ out{};
};

UnitreeTransport::UnitreeTransport(const std::string& network_interface, bool release_mode) : impl_(new Impl) {
  try {
    unitree::robot::ChannelFactory::Instance()->Init(0, network_interface);
    if (release_mode) {
      unitree::robot::b2::MotionSwitcherClient msc;
      msc.SetTimeout(5.0f);
      msc.Init();
      std::string form, name;
      for (int tries = 0; tries < 50; ++tries) {
        if (msc.CheckMode(form, name) != 0 || name.empty()) break;  // no service holds the motors
        msc.ReleaseMode();
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
      }
    }
    impl_->publisher.reset(new unitree::robot::ChannelPublisher<sdk::LowCmd_>("rt/lowcmd"));
    impl_->publisher->InitChannel();
    impl_->subscriber.reset(new unitree::robot::ChannelSubscriber<sdk::LowState_>("rt/lowstate"));
    Impl* impl = impl_.get();
    impl_->subscriber->InitChannel(
        [impl](const void* msg) {
          Stamped s;
          from_sdk(*static_cast<const sdk::LowState_*>(msg), s.state);
          s.stamp = monotonic_now();
          impl->mailbox.write(s);
        },
        1);
  } catch (const std::exception& e) {
    throw Error(Status::IO, "unitree sdk2 on interface '" + network_interface + "': " + e.what());
  }
}

UnitreeTransport::~UnitreeTransport() = default;

bool UnitreeTransport::receive(LowState& state, double& stamp) {
  if (impl_->mailbox.read(impl_->latest)) impl_->have = true;
  if (!impl_->have) return false;
  state = impl_->latest.state;
  stamp = impl_->latest.stamp;  // unchanged if no new message: the watchdog sees it age
  return true;
}

bool UnitreeTransport::send(const LowCmd& cmd) {
  to_sdk(cmd, impl_->out);
  return impl_->publisher->Write(impl_->out);
}

}  // namespace hdc::h1
