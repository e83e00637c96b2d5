// H1 messages: the LowCmd CRC against independent implementations and a reference computed
// from the unitree_sdk2_python struct layout (tests/ref/h1_lowcmd_crc.py).
#include <catch2/catch.hpp>

#include <cstring>
#include <random>
#include <vector>

#include "h1_msgs.h"

namespace {

// Table-driven CRC-32/MPEG-2 over bytes (poly 0x04C11DB7, init 0xFFFFFFFF, no reflection, no
// xorout) — the textbook byte-wise form, written independently of crc32_words.
uint32_t crc32_mpeg2(const uint8_t* data, size_t n) {
  uint32_t table[256];
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i << 24;
    for (int k = 0; k < 8; ++k) c = (c & 0x80000000u) ? (c << 1) ^ 0x04C11DB7u : (c << 1);
    table[i] = c;
  }
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) crc = (crc << 8) ^ table[((crc >> 24) ^ data[i]) & 0xFFu];
  return crc;
}

// The loop as Unitree's examples write it: shift, then xor the polynomial for a set data bit.
uint32_t crc32_unitree_style(const uint32_t* ptr, uint32_t len) {
  uint32_t crc = 0xFFFFFFFFu;
  for (uint32_t i = 0; i < len; ++i) {
    uint32_t xbit = 1u << 31;
    const uint32_t data = ptr[i];
    for (int bits = 0; bits < 32; ++bits) {
      if (crc & 0x80000000u) {
        crc <<= 1;
        crc ^= 0x04C11DB7u;
      } else {
        crc <<= 1;
      }
      if (data & xbit) crc ^= 0x04C11DB7u;
      xbit >>= 1;
    }
  }
  return crc;
}

std::vector<uint8_t> big_endian_bytes(const std::vector<uint32_t>& w) {
  std::vector<uint8_t> b;
  for (uint32_t x : w)
    for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<uint8_t>(x >> s));
  return b;
}

bool weak_h1[hdc::h1::kNumMotors] = {false, false, false, false, false, false, false, false, false, false,
                                     true,  true,  true,  true,  true,  true,  true,  true,  true,  true};

}  // namespace

TEST_CASE("the byte-wise reference CRC is CRC-32/MPEG-2", "[h1_sdk][crc]") {
  const char* check = "123456789";
  CHECK(crc32_mpeg2(reinterpret_cast<const uint8_t*>(check), 9) == 0x0376E6E7u);  // catalogue check value
}

TEST_CASE("crc32_words equals CRC-32/MPEG-2 over each word's big-endian bytes", "[h1_sdk][crc]") {
  // "12345678" as two MSB-first words.
  const std::vector<uint32_t> w = {0x31323334u, 0x35363738u};
  const auto b = big_endian_bytes(w);
  CHECK(hdc::h1::crc32_words(w.data(), w.size()) == crc32_mpeg2(b.data(), b.size()));
  CHECK(hdc::h1::crc32_words(nullptr, 0) == 0xFFFFFFFFu);
  std::mt19937 gen(7);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<uint32_t> r(1 + gen() % 300);
    for (auto& x : r) x = gen();
    const auto rb = big_endian_bytes(r);
    const uint32_t c = hdc::h1::crc32_words(r.data(), r.size());
    REQUIRE(c == crc32_mpeg2(rb.data(), rb.size()));
    REQUIRE(c == crc32_unitree_style(r.data(), static_cast<uint32_t>(r.size())));
  }
}

TEST_CASE("LowCmd CRC matches the unitree_sdk2_python layout reference", "[h1_sdk][crc]") {
  using namespace hdc::h1;
  LowCmd cmd = make_low_cmd(weak_h1);
  // Values of tests/ref/h1_lowcmd_crc.py (python3 tests/ref/h1_lowcmd_crc.py).
  CHECK(cmd.crc == 0xF6575A86u);  // "idle crc"
  cmd.frame_reserve = 0;
  cmd.sn[0] = 1;
  cmd.sn[1] = 2;
  cmd.version[0] = 3;
  cmd.version[1] = 4;
  cmd.bandwidth = 0x1234;
  for (int m = 0; m < kNumMotors; ++m) {
    MotorCmd& c = cmd.motor_cmd[m];
    c.q = static_cast<float>(0.1 * m);
    c.dq = static_cast<float>(-0.05 * m);
    c.tau = 0.5f;
    c.kp = static_cast<float>(10.0 + m);
    c.kd = static_cast<float>(0.25 * m);
    c.reserve[0] = static_cast<uint32_t>(m);
    c.reserve[1] = 0;
    c.reserve[2] = 0xDEADBEEFu;
  }
  cmd.bms_cmd.off = 1;
  cmd.bms_cmd.reserve[0] = 2;
  cmd.bms_cmd.reserve[1] = 3;
  cmd.bms_cmd.reserve[2] = 4;
  for (int i = 0; i < 40; ++i) cmd.wireless_remote[i] = static_cast<uint8_t>(i);
  for (int i = 0; i < 12; ++i) cmd.led[i] = static_cast<uint8_t>(100 + i);
  cmd.fan[0] = 7;
  cmd.fan[1] = 8;
  cmd.gpio = 9;
  cmd.reserve = 0xCAFEBABEu;
  seal(cmd);
  CHECK(sizeof(LowCmd) == 812);  // "size"
  CHECK(cmd.crc == 0xEBE0AD6Cu);  // "crc"
  CHECK(low_cmd_crc(cmd) == cmd.crc);
  // The crc word itself is not covered; every other field is.
  LowCmd other = cmd;
  other.crc ^= 0xFFFFFFFFu;
  CHECK(low_cmd_crc(other) == cmd.crc);
  other = cmd;
  other.motor_cmd[19].kd += 1.0f;
  CHECK(low_cmd_crc(other) != cmd.crc);
  other = cmd;
  other.reserve ^= 1u;
  CHECK(low_cmd_crc(other) != cmd.crc);
}

TEST_CASE("make_low_cmd sets the header, motor modes and zero-torque stop values", "[h1_sdk]") {
  using namespace hdc::h1;
  const LowCmd cmd = make_low_cmd(weak_h1);
  CHECK(cmd.head[0] == 0xFE);
  CHECK(cmd.head[1] == 0xEF);
  CHECK(cmd.level_flag == 0xFF);
  CHECK(cmd.gpio == 0);
  for (int m = 0; m < kNumMotors; ++m) {
    INFO("motor " << m);
    CHECK(cmd.motor_cmd[m].mode == (m >= 10 ? kModeWeak : kModeStrong));
    CHECK(cmd.motor_cmd[m].kp == 0.0f);
    CHECK(cmd.motor_cmd[m].kd == 0.0f);
    CHECK(cmd.motor_cmd[m].tau == 0.0f);
    CHECK(cmd.motor_cmd[m].q == kPosStop);
    CHECK(cmd.motor_cmd[m].dq == kVelStop);
  }
  // Padding is zero (it is part of the CRC): bytes 21..23 after bandwidth, 1..3 in each motor.
  const auto* bytes = reinterpret_cast<const uint8_t*>(&cmd);
  for (size_t i = 22; i < 24; ++i) CHECK(bytes[i] == 0);
  for (int m = 0; m < kNumMotors; ++m)
    for (size_t i = 1; i < 4; ++i) CHECK(bytes[offsetof(LowCmd, motor_cmd) + 36 * m + i] == 0);
  CHECK(bytes[803] == 0);
}
