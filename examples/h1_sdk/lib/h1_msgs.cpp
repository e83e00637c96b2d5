// LowCmd construction and the Unitree CRC-32 (h1_msgs.h).
#include "h1_msgs.h"

#include <cstring>

namespace hdc::h1 {

uint32_t crc32_words(const uint32_t* words, size_t count) noexcept {
  constexpr uint32_t kPoly = 0x04C11DB7u;
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < count; ++i) {
    const uint32_t data = words[i];
    for (int bit = 31; bit >= 0; --bit) {
      // Shift the register, then fold in the next message bit (MSB first).
      const bool top = (crc & 0x80000000u) != 0;
      crc <<= 1;
      if (top != (((data >> bit) & 1u) != 0)) crc ^= kPoly;
    }
  }
  return crc;
}

uint32_t low_cmd_crc(const LowCmd& cmd) noexcept {
  constexpr size_t kWords = sizeof(LowCmd) / 4 - 1;
  uint32_t words[kWords];
  std::memcpy(words, &cmd, sizeof words);  // the struct's own bytes, host byte order (as the SDK)
  return crc32_words(words, kWords);
}

LowCmd make_low_cmd(const bool weak[kNumMotors]) noexcept {
  LowCmd cmd;
  std::memset(&cmd, 0, sizeof cmd);
  cmd.head[0] = kHead0;
  cmd.head[1] = kHead1;
  cmd.level_flag = kLevelLow;
  cmd.gpio = 0;
  for (int m = 0; m < kNumMotors; ++m) {
    MotorCmd& mc = cmd.motor_cmd[m];
    mc.mode = weak[m] ? kModeWeak : kModeStrong;
    mc.q = kPosStop;
    mc.dq = kVelStop;
    mc.kp = mc.kd = mc.tau = 0.0f;
  }
  seal(cmd);
  return cmd;
}

}  // namespace hdc::h1
