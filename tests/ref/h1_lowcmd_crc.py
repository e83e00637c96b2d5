#!/usr/bin/env python3
"""Independent reference for the H1 LowCmd CRC (tests/h1_sdk/test_h1_msgs.cpp).

Packs a LowCmd filled with the test pattern below using the struct layout of
unitree_sdk2_python (format '<4B4IH2x' + 'B3x5f3I' * 20 + '4B' + '55Bx2I', natural alignment,
zero padding) and computes Unitree's CRC-32 (poly 0x04C11DB7, init 0xFFFFFFFF, MSB-first, over
all little-endian 32-bit words except the trailing crc) with a plain bitwise loop. Prints the
size and the CRC; the C++ test hard-codes both. Run: python3 tests/ref/h1_lowcmd_crc.py
"""
import struct

FMT = "<4B4IH2x" + "B3x5f3I" * 20 + "4B" + "55Bx2I"
WEAK = set(range(10, 20))


def crc32_words(words):
    crc = 0xFFFFFFFF
    for data in words:
        xbit = 1 << 31
        for _ in range(32):
            if crc & 0x80000000:
                crc = ((crc << 1) ^ 0x04C11DB7) & 0xFFFFFFFF
            else:
                crc = (crc << 1) & 0xFFFFFFFF
            if data & xbit:
                crc ^= 0x04C11DB7
            xbit >>= 1
    return crc


def pattern():
    v = [0xFE, 0xEF, 0xFF, 0x00, 1, 2, 3, 4, 0x1234]
    for m in range(20):
        mode = 0x01 if m in WEAK else 0x0A
        v += [mode, 0.1 * m, -0.05 * m, 0.5, 10.0 + m, 0.25 * m, m, 0, 0xDEADBEEF]
    v += [1, 2, 3, 4]                      # bms_cmd: off, reserve[3]
    v += list(range(40))                   # wireless_remote
    v += [100 + i for i in range(12)]      # led
    v += [7, 8, 9]                         # fan[2], gpio
    v += [0xCAFEBABE, 0]                   # reserve, crc
    return v


def main():
    raw = struct.pack(FMT, *pattern())
    words = struct.unpack("<%dI" % (len(raw) // 4), raw)
    print("size", len(raw))
    print("crc 0x%08X" % crc32_words(words[:-1]))
    # The all-idle command (make_low_cmd: modes, stop values, zero gains) as a second value.
    v = [0xFE, 0xEF, 0xFF, 0x00, 0, 0, 0, 0, 0]
    for m in range(20):
        v += [0x01 if m in WEAK else 0x0A, 2.146e9, 16000.0, 0.0, 0.0, 0.0, 0, 0, 0]
    v += [0] * 4 + [0] * 40 + [0] * 12 + [0, 0, 0] + [0, 0]
    raw = struct.pack(FMT, *v)
    words = struct.unpack("<%dI" % (len(raw) // 4), raw)
    print("idle crc 0x%08X" % crc32_words(words[:-1]))


if __name__ == "__main__":
    main()
