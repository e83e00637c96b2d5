// The machine's limits for a control tick, measured in the benchmark's own run: a streaming
// read (GB/s, one thread) and a register-only multiply-add loop (MACs/s at a kernel's vector
// width). A tick that reads B weight bytes and does M multiply-adds cannot beat
// B / read rate nor M / MAC rate; hdc-bench reports its p50 against both.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <new>
#include <vector>

#include "hdc/dit.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define HDC_BOUNDS_X86 1
#endif

namespace hdc_bench {

using BoundsClock = std::chrono::steady_clock;

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// ---- streaming read: the widest loads the CPU has, four independent sums -----------------
#ifdef HDC_BOUNDS_X86
__attribute__((target("avx512f"))) inline float read_avx512(const float* p, size_t n) {
  __m512 a0 = _mm512_setzero_ps(), a1 = a0, a2 = a0, a3 = a0;
  for (size_t i = 0; i + 64 <= n; i += 64) {
    a0 = _mm512_add_ps(a0, _mm512_load_ps(p + i));
    a1 = _mm512_add_ps(a1, _mm512_load_ps(p + i + 16));
    a2 = _mm512_add_ps(a2, _mm512_load_ps(p + i + 32));
    a3 = _mm512_add_ps(a3, _mm512_load_ps(p + i + 48));
  }
  alignas(64) float o[16];
  _mm512_store_ps(o, _mm512_add_ps(_mm512_add_ps(a0, a1), _mm512_add_ps(a2, a3)));
  float s = 0;
  for (float x : o) s += x;
  return s;
}
__attribute__((target("avx2"))) inline float read_avx2(const float* p, size_t n) {
  __m256 a0 = _mm256_setzero_ps(), a1 = a0, a2 = a0, a3 = a0;
  for (size_t i = 0; i + 32 <= n; i += 32) {
    a0 = _mm256_add_ps(a0, _mm256_load_ps(p + i));
    a1 = _mm256_add_ps(a1, _mm256_load_ps(p + i + 8));
    a2 = _mm256_add_ps(a2, _mm256_load_ps(p + i + 16));
    a3 = _mm256_add_ps(a3, _mm256_load_ps(p + i + 24));
  }
  alignas(32) float o[8];
  _mm256_store_ps(o, _mm256_add_ps(_mm256_add_ps(a0, a1), _mm256_add_ps(a2, a3)));
  float s = 0;
  for (float x : o) s += x;
  return s;
}
#endif
inline float read_plain(const float* p, size_t n) {
  float a[8] = {0};
  for (size_t i = 0; i + 8 <= n; i += 8)
    for (int j = 0; j < 8; ++j) a[j] += p[i + j];
  return a[0] + a[1] + a[2] + a[3] + a[4] + a[5] + a[6] + a[7];
}

// Median GB/s of `reps` sequential passes over a buffer of `bytes` (one thread), each pass
// like a tick's: the whole buffer again, so the caches hold what of it they can.
inline double read_gbs(size_t bytes, int reps) {
  const size_t n = std::max<size_t>(bytes / sizeof(float) / 64 * 64, 64);
  float* p = static_cast<float*>(std::aligned_alloc(64, n * sizeof(float)));
  if (!p) throw std::bad_alloc();
  for (size_t i = 0; i < n; ++i) p[i] = static_cast<float>(i & 7);
  volatile float sink = 0;
  std::vector<double> s;
  for (int r = 0; r <= reps; ++r) {  // pass 0 warms up
    const auto t0 = BoundsClock::now();
#ifdef HDC_BOUNDS_X86
    if (hdc::kernel_supported(hdc::Kernel::Avx512))
      sink = sink + read_avx512(p, n);
    else if (hdc::kernel_supported(hdc::Kernel::Avx2))
      sink = sink + read_avx2(p, n);
    else
#endif
      sink = sink + read_plain(p, n);
    if (r > 0) s.push_back(std::chrono::duration<double>(BoundsClock::now() - t0).count());
  }
  std::free(p);
  return n * sizeof(float) / median(s) / 1e9;
}

// ---- multiply-adds in registers: 16 independent accumulators, nothing from memory -------------
constexpr int kMacIters = 1 << 16;
#ifdef HDC_BOUNDS_X86
__attribute__((target("avx512f"))) inline float macs_avx512(float seed) {
  __m512 a[16];
  for (int j = 0; j < 16; ++j) a[j] = _mm512_set1_ps(seed + j);
  const __m512 m = _mm512_set1_ps(0.999f), c = _mm512_set1_ps(1e-3f);
  for (int i = 0; i < kMacIters; ++i) {
#pragma GCC unroll 16
    for (int j = 0; j < 16; ++j) a[j] = _mm512_fmadd_ps(a[j], m, c);  // unrolled: a[] stays in registers
  }
  __m512 s = a[0];
  for (int j = 1; j < 16; ++j) s = _mm512_add_ps(s, a[j]);
  alignas(64) float o[16];
  _mm512_store_ps(o, s);
  return o[0];
}
__attribute__((target("avx2,fma"))) inline float macs_avx2(float seed) {
  __m256 a[12];  // of 16 registers: two for the constants
  for (int j = 0; j < 12; ++j) a[j] = _mm256_set1_ps(seed + j);
  const __m256 m = _mm256_set1_ps(0.999f), c = _mm256_set1_ps(1e-3f);
  for (int i = 0; i < kMacIters; ++i) {
#pragma GCC unroll 12
    for (int j = 0; j < 12; ++j) a[j] = _mm256_fmadd_ps(a[j], m, c);
  }
  __m256 s = a[0];
  for (int j = 1; j < 12; ++j) s = _mm256_add_ps(s, a[j]);
  alignas(32) float o[8];
  _mm256_store_ps(o, s);
  return o[0];
}
#endif
// What the compiler makes of multiply-adds at the build's ISA (baseline x86-64: SSE mul + add,
// 64 lanes in 16 registers).
inline float macs_plain(float seed) {
  float a[64];
  for (int j = 0; j < 64; ++j) a[j] = seed + j;
  for (int i = 0; i < kMacIters; ++i) {
#pragma GCC unroll 64
    for (int j = 0; j < 64; ++j) a[j] = a[j] * 0.999f + 1e-3f;
  }
  float s = 0;
  for (float x : a) s += x;
  return s;
}

// Median multiply-adds per second (one thread) at the vector width of kernel `k` (resolved).
inline double mac_rate(hdc::Kernel k, int reps = 21) {
  k = hdc::resolve_kernel(k);
  double per_call = 64.0 * kMacIters;
  std::vector<double> s;
  volatile float sink = 0;
  for (int r = 0; r <= reps; ++r) {
    const auto t0 = BoundsClock::now();
#ifdef HDC_BOUNDS_X86
    if (k == hdc::Kernel::Avx512) {
      sink = sink + macs_avx512(sink);
      per_call = 16.0 * 16 * kMacIters;
    } else if (k == hdc::Kernel::Avx2) {
      sink = sink + macs_avx2(sink);
      per_call = 12.0 * 8 * kMacIters;
    } else
#endif
      sink = sink + macs_plain(sink);
    if (r > 0) s.push_back(std::chrono::duration<double>(BoundsClock::now() - t0).count());
  }
  return per_call / median(s);
}

}  // namespace hdc_bench
