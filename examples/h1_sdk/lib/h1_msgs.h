// h1_msgs.h — plain C++ mirrors of the Unitree H1 low-level messages (unitree_go IDL, 20 motors:
// LowCmd_, LowState_, MotorCmd_, MotorState_, IMUState_, BmsCmd_, BmsState_), with the fields in
// the IDL's order (docs/robot.md "SDK messages"), and the LowCmd CRC.
//
// These are our own definitions, not the SDK's. What goes on the wire is the SDK's DDS (CDR)
// serialization of its generated classes — never a memcpy of these structs. The in-memory
// layout still matters for one thing: the robot checks LowCmd.crc, which the SDK examples
// compute over the *in-memory* words of the generated class (natural alignment, C++ member
// order). These structs have that same layout (static_asserts below; the sizes equal the
// unitree_sdk2_python pack formats), so crc over them equals the SDK's. Padding bytes take part
// in the CRC: build commands with make_low_cmd() (which zeroes them), never by aggregate init.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hdc::h1 {

constexpr int kNumMotors = 20;
constexpr uint8_t kHead0 = 0xFE, kHead1 = 0xEF;  // LowCmd.head
constexpr uint8_t kLevelLow = 0xFF;              // LowCmd.level_flag: low-level control
constexpr uint8_t kModeWeak = 0x01;              // MotorCmd.mode for weak motors (ankles, arms)
constexpr uint8_t kModeStrong = 0x0A;            // MotorCmd.mode for the others
constexpr float kPosStop = 2.146e9f;             // MotorCmd.q "no position loop"
constexpr float kVelStop = 16000.0f;             // MotorCmd.dq "no velocity loop"

struct MotorCmd {
  uint8_t mode;
  float q, dq, tau, kp, kd;
  uint32_t reserve[3];
};

struct BmsCmd {
  uint8_t off;
  uint8_t reserve[3];
};

struct LowCmd {
  uint8_t head[2];
  uint8_t level_flag;
  uint8_t frame_reserve;
  uint32_t sn[2];
  uint32_t version[2];
  uint16_t bandwidth;
  MotorCmd motor_cmd[kNumMotors];
  BmsCmd bms_cmd;
  uint8_t wireless_remote[40];
  uint8_t led[12];
  uint8_t fan[2];
  uint8_t gpio;
  uint32_t reserve;
  uint32_t crc;
};

struct IMUState {
  float quaternion[4];  // w, x, y, z (IMU body orientation in the world)
  float gyroscope[3];   // rad/s, IMU frame
  float accelerometer[3];
  float rpy[3];
  uint8_t temperature;
};

struct MotorState {
  uint8_t mode;
  float q, dq, ddq, tau_est, q_raw, dq_raw, ddq_raw;
  uint8_t temperature;
  uint32_t lost;
  uint32_t reserve[2];
};

struct BmsState {
  uint8_t version_high, version_low, status, soc;
  int32_t current;
  uint16_t cycle;
  uint8_t bq_ntc[2];
  uint8_t mcu_ntc[2];
  uint16_t cell_vol[15];
};

struct LowState {
  uint8_t head[2];
  uint8_t level_flag;
  uint8_t frame_reserve;
  uint32_t sn[2];
  uint32_t version[2];
  uint16_t bandwidth;
  IMUState imu_state;
  MotorState motor_state[kNumMotors];
  BmsState bms_state;
  int16_t foot_force[4];
  int16_t foot_force_est[4];
  uint32_t tick;
  uint8_t wireless_remote[40];
  uint8_t bit_flag;
  float adc_reel;
  float power_v;
  float power_a;
  uint16_t fan_frequency[4];
  uint32_t reserve;
  uint32_t crc;
};

// The layout the SDK's CRC sees (sizes = unitree_sdk2_python's LowCmd/LowState pack formats).
static_assert(sizeof(MotorCmd) == 36 && offsetof(MotorCmd, q) == 4 && offsetof(MotorCmd, reserve) == 24);
static_assert(sizeof(IMUState) == 56 && sizeof(MotorState) == 48 && sizeof(BmsState) == 44);
static_assert(offsetof(LowCmd, bandwidth) == 20 && offsetof(LowCmd, motor_cmd) == 24);
static_assert(offsetof(LowCmd, bms_cmd) == 744 && offsetof(LowCmd, gpio) == 802);
static_assert(offsetof(LowCmd, reserve) == 804 && offsetof(LowCmd, crc) == 808 && sizeof(LowCmd) == 812);
static_assert(offsetof(LowState, imu_state) == 24 && offsetof(LowState, motor_state) == 80);
static_assert(offsetof(LowState, bms_state) == 1040 && offsetof(LowState, tick) == 1100);
static_assert(offsetof(LowState, adc_reel) == 1148 && offsetof(LowState, crc) == 1172 && sizeof(LowState) == 1176);

// Unitree's CRC-32: polynomial 0x04C11DB7, init 0xFFFFFFFF, no reflection, no final xor, fed
// MSB-first one 32-bit word at a time (= CRC-32/MPEG-2 over each word's big-endian bytes).
uint32_t crc32_words(const uint32_t* words, size_t count) noexcept;
// CRC over every 32-bit word of cmd except the trailing crc (the SDK's
// Crc32Core((uint32_t*)&cmd, (sizeof(cmd) >> 2) - 1)).
uint32_t low_cmd_crc(const LowCmd& cmd) noexcept;
// A command with zeroed padding, head/level_flag set, every motor in its SDK mode with zero
// gains and the stop values (= zero torque). weak[m] says whether motor m is a weak motor.
LowCmd make_low_cmd(const bool weak[kNumMotors]) noexcept;
// Sets cmd.crc = low_cmd_crc(cmd).
inline void seal(LowCmd& cmd) noexcept { cmd.crc = low_cmd_crc(cmd); }

}  // namespace hdc::h1
