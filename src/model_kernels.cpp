// The kernels of the DiT: the linear layers y = x Wᵀ + b for a handful of tokens (most of the
// tick), and the layer norm, attention and GELU between them.
//
// With T <= ~8 tokens the product is bound by reading W: every weight is used T times and then
// never again this call. W is therefore packed in panels (dit_impl.h) that one pass reads front
// to back as a single stream: per input i the panel holds up to 64 outputs side by side, so a
// step is a few aligned vector loads of weights, one broadcast of x[t][i] per token and a
// vector FMA per (token, vector) into accumulators that are the outputs themselves — no
// horizontal sums, and bias / residual are added with one vector op per 16 outputs. The x86
// SIMD kernels are compiled with target attributes and chosen at run time, so the library
// builds for baseline x86-64; NEON is baseline AArch64 and needs neither. BF16 weights (the
// top half of a float32) are widened in registers: a 32-bit word holds the same output for
// inputs i and i+1, so one shift and one mask give both.
// Every kernel adds the products of one output in input order, so a BF16 matrix gives bitwise
// the result of the float32 matrix of the same values within a kernel. INT8 weights are the
// float32 layout in bytes: 16 outputs of one input are a 16-byte load, sign-extended and
// converted in registers; the sums are of x·q and each output is multiplied by its row scale
// once, at the store (so it agrees with the dequantized float32 matrix to float32 rounding).
#include <Eigen/Core>
#include <unsupported/Eigen/SpecialFunctions>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>

#include "dit_impl.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define HDC_HAVE_AVX2_KERNEL 1
#include <immintrin.h>
#endif
// NEON (Advanced SIMD) is part of the AArch64 baseline: compiled in, no run-time check.
#if defined(__aarch64__) && defined(__ARM_NEON)
#define HDC_HAVE_NEON_KERNEL 1
#include <arm_neon.h>
#endif

namespace hdc {
namespace detail {

void AlignedFloats::Free::operator()(float* p) const noexcept { std::free(p); }

void AlignedFloats::allocate(size_t n) {
  const size_t bytes = (n * sizeof(float) + 63) / 64 * 64;
  void* p = std::aligned_alloc(64, bytes ? bytes : 64);
  if (!p) throw std::bad_alloc();
  std::memset(p, 0, bytes ? bytes : 64);
  ptr.reset(static_cast<float*>(p));
  size = n;
}

size_t Lin::weight_elements(int out, int in, Packing k) noexcept {
  return static_cast<size_t>((out + 15) / 16 * 16) * static_cast<size_t>(k == Packing::BF16 ? (in + 1) / 2 * 2 : in);
}

size_t Lin::bytes() const noexcept {
  const Packing k = wh ? Packing::BF16 : wq ? Packing::I8 : Packing::F32;
  const size_t el = k == Packing::BF16 ? sizeof(uint16_t) : k == Packing::I8 ? sizeof(int8_t) : sizeof(float);
  return weight_elements(out, in, k) * el + static_cast<size_t>(wq ? 2 : 1) * out * sizeof(float);
}

namespace {

inline float bf16_to_f32(uint16_t h) noexcept {
  const uint32_t bits = static_cast<uint32_t>(h) << 16;
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

// Panel p of a layer: its first output, its width (outputs), its padded width and its weights.
struct Panel {
  int col, width, wp;
};
inline Panel panel(const Lin& l, int p) noexcept {
  const int col = p * kPanel;
  const int width = l.out - col < kPanel ? l.out - col : kPanel;
  return Panel{col, width, (width + 15) / 16 * 16};
}
inline int num_panels(const Lin& l) noexcept { return (l.out + kPanel - 1) / kPanel; }
inline size_t panel_offset(const Lin& l, int p) noexcept {  // elements before panel p (all earlier ones are full)
  return static_cast<size_t>(p) * kPanel * static_cast<size_t>(l.wh ? (l.in + 1) / 2 * 2 : l.in);
}

inline void store(float* y, float v, bool acc) noexcept { *y = acc ? *y + v : v; }
// Output c (of the layer) from its sum: the row scale of an int8 matrix, then the bias.
inline float finish(const Lin& l, int c, float sum) noexcept { return (l.wq ? sum * l.s[c] : sum) + l.b[c]; }

void linear_generic(const Lin& l, const float* x, int ldx, int T, float* y, int ldy, bool acc) noexcept {
  float a[kPanel];
  for (int p = 0; p < num_panels(l); ++p) {
    const Panel pn = panel(l, p);
    for (int t = 0; t < T; ++t) {
      const float* xt = x + static_cast<ptrdiff_t>(t) * ldx;
      for (int c = 0; c < pn.wp; ++c) a[c] = 0.0f;
      if (l.wh) {
        const uint16_t* w = l.wh + panel_offset(l, p);
        for (int i = 0; i < l.in; ++i) {
          // Inputs 2k and 2k+1 of output c share the 32-bit word c of the pair's row.
          const uint16_t* wi = w + static_cast<ptrdiff_t>(i / 2) * 2 * pn.wp + (i & 1);
          for (int c = 0; c < pn.wp; ++c) a[c] += bf16_to_f32(wi[2 * c]) * xt[i];
        }
      } else if (l.wq) {
        const int8_t* w = l.wq + panel_offset(l, p);
        for (int i = 0; i < l.in; ++i)
          for (int c = 0; c < pn.wp; ++c) a[c] += static_cast<float>(w[static_cast<ptrdiff_t>(i) * pn.wp + c]) * xt[i];
      } else {
        const float* w = l.w + panel_offset(l, p);
        for (int i = 0; i < l.in; ++i)
          for (int c = 0; c < pn.wp; ++c) a[c] += w[static_cast<ptrdiff_t>(i) * pn.wp + c] * xt[i];
      }
      float* yt = y + static_cast<ptrdiff_t>(t) * ldy + pn.col;
      for (int c = 0; c < pn.width; ++c) store(yt + c, finish(l, pn.col + c, a[c]), acc);
    }
  }
}

// Exact GELU 0.5 x (1 + erf(x/√2)); Eigen's vectorized float erf is accurate to a few ulp.
void gelu_generic(float* x, int n) noexcept {
  Eigen::Map<Eigen::ArrayXf> a(x, n);
  a = 0.5f * a * (1.0f + (a * static_cast<float>(M_SQRT1_2)).erf());
}

// Eight partial sums each for mean and variance: one serial chain of d dependent additions
// costs more than the rest of the norm.
void layer_norm_generic(const float* g, const float* b, int d, const float* x, int ld, int T, float* y) noexcept {
  const int d8 = d / 8 * 8;
  for (int t = 0; t < T; ++t) {
    const float* xt = x + static_cast<ptrdiff_t>(t) * ld;
    float* yt = y + static_cast<ptrdiff_t>(t) * ld;
    double s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    for (int i = 0; i < d8; i += 8)
      for (int k = 0; k < 8; ++k) s[k] += xt[i + k];
    for (int i = d8; i < d; ++i) s[0] += xt[i];
    const double mean = (((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]))) / d;
    double v[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    for (int i = 0; i < d8; i += 8)
      for (int k = 0; k < 8; ++k) v[k] += (xt[i + k] - mean) * (xt[i + k] - mean);
    for (int i = d8; i < d; ++i) v[0] += (xt[i] - mean) * (xt[i] - mean);
    const double var = (((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7]))) / d;
    const float inv = static_cast<float>(1.0 / std::sqrt(var + 1e-5));
    const float m = static_cast<float>(mean);
    for (int i = 0; i < d; ++i) yt[i] = (xt[i] - m) * inv * g[i] + b[i];
  }
}

void attention_generic(const AttentionShape& a, const float* q, int ldq, const float* k, const float* v, int ldkv,
                       float* o, int ldo, float* s) noexcept {
  const int dh = a.dh;
  const float scale = static_cast<float>(1.0 / std::sqrt(static_cast<double>(dh)));
  for (int i = 0; i < a.T; ++i) {
    const float* qi = q + static_cast<ptrdiff_t>(i) * ldq;
    float* oi = o + static_cast<ptrdiff_t>(i) * ldo;
    const int n = a.causal ? std::min(i + 1, a.S) : a.S;
    for (int h = 0; h < a.H; ++h) {
      const int off = h * dh;
      const Eigen::Map<const Eigen::VectorXf> qv(qi + off, dh);
      float mx = -INFINITY;
      for (int j = 0; j < n; ++j) {
        const Eigen::Map<const Eigen::VectorXf> kv(k + static_cast<ptrdiff_t>(j) * ldkv + off, dh);
        s[j] = qv.dot(kv) * scale;
        mx = std::max(mx, s[j]);
      }
      float sum = 0.0f;
      for (int j = 0; j < n; ++j) {
        s[j] = std::exp(s[j] - mx);
        sum += s[j];
      }
      Eigen::Map<Eigen::VectorXf> ov(oi + off, dh);
      ov.setZero();
      for (int j = 0; j < n; ++j)
        ov += (s[j] / sum) * Eigen::Map<const Eigen::VectorXf>(v + static_cast<ptrdiff_t>(j) * ldkv + off, dh);
    }
  }
}

#ifdef HDC_HAVE_AVX2_KERNEL
#define HDC_AVX2 __attribute__((target("avx2,fma")))
#define HDC_AVX512 __attribute__((target("avx512f,avx2,fma")))

// The lanes of a 16-float vector that hold the first n (of what is left) elements.
inline __mmask16 mask16(int n) noexcept { return static_cast<__mmask16>(n >= 16 ? 0xFFFF : (1u << n) - 1); }

// Calls f.template run<NT, NV>() for runtime 1 <= nt, nv <= 4.
template <int NV, typename F>
inline void dispatch_nt(int nt, const F& f) noexcept {
  switch (nt) {
    case 4: f.template run<4, NV>(); break;
    case 3: f.template run<3, NV>(); break;
    case 2: f.template run<2, NV>(); break;
    default: f.template run<1, NV>(); break;
  }
}
template <typename F>
inline void dispatch(int nt, int nv, const F& f) noexcept {
  switch (nv) {
    case 4: dispatch_nt<4>(nt, f); break;
    case 3: dispatch_nt<3>(nt, f); break;
    case 2: dispatch_nt<2>(nt, f); break;
    default: dispatch_nt<1>(nt, f); break;
  }
}

// Software prefetch this many inputs ahead (16 KB for a full float32 panel; 32 and 128 were
// slower): the hardware prefetcher alone leaves the float32 loop waiting on loads (perf: ~60 %
// of its cycles).
constexpr int kAhead = 64;
// One panel against up to four tokens: NV vectors of 16 outputs × NT tokens of accumulators.
struct Panel512 {
  const Lin& l;
  const float* x;
  int ldx;
  float* y;
  int ldy;
  bool acc;
  Panel pn;
  size_t off;

  template <int NT, int NV>
  HDC_AVX512 void run() const noexcept {
    __m512 a[NT][NV];
    for (int t = 0; t < NT; ++t)
      for (int v = 0; v < NV; ++v) a[t][v] = _mm512_setzero_ps();
    const float* xs[NT];
    for (int t = 0; t < NT; ++t) xs[t] = x + static_cast<ptrdiff_t>(t) * ldx;
    const int in = l.in;
    if (l.wh) {
      const __m512i* w = reinterpret_cast<const __m512i*>(l.wh + off);
      const __m512i hi_mask = _mm512_set1_epi32(static_cast<int>(0xFFFF0000u));
      int i = 0;
      for (; i + 2 <= in; i += 2, w += NV) {
        __m512 w0[NV], w1[NV];
        for (int v = 0; v < NV; ++v) {
          const __m512i raw = _mm512_load_si512(w + v);
          // maskz: the plain form passes _mm512_undefined_epi32() that GCC 12 flags (-Wuninitialized).
          w0[v] = _mm512_castsi512_ps(_mm512_maskz_slli_epi32(0xFFFF, raw, 16));
          w1[v] = _mm512_castsi512_ps(_mm512_and_si512(raw, hi_mask));
        }
        for (int t = 0; t < NT; ++t) {
          const __m512 x0 = _mm512_set1_ps(xs[t][i]);
          for (int v = 0; v < NV; ++v) a[t][v] = _mm512_fmadd_ps(w0[v], x0, a[t][v]);
          const __m512 x1 = _mm512_set1_ps(xs[t][i + 1]);
          for (int v = 0; v < NV; ++v) a[t][v] = _mm512_fmadd_ps(w1[v], x1, a[t][v]);
        }
      }
      if (i < in) {  // odd input count: the last pair's upper halves are padding
        for (int v = 0; v < NV; ++v) {
          const __m512 w0 = _mm512_castsi512_ps(_mm512_maskz_slli_epi32(0xFFFF, _mm512_load_si512(w + v), 16));
          for (int t = 0; t < NT; ++t) a[t][v] = _mm512_fmadd_ps(w0, _mm512_set1_ps(xs[t][i]), a[t][v]);
        }
      }
    } else if (l.wq) {
      const int8_t* w = l.wq + off;
      int i = 0;
      // Two inputs per iteration, no software prefetch (the hardware prefetcher keeps up with
      // int8's quarter of float32's bytes): fewer non-FMA instructions per multiply-add.
      for (; i + 2 <= in; i += 2, w += 2 * NV * 16) {
        __m512 w0[NV], w1[NV];
        for (int v = 0; v < NV; ++v) {
          const __m128i q0 = _mm_load_si128(reinterpret_cast<const __m128i*>(w + 16 * v));
          const __m128i q1 = _mm_load_si128(reinterpret_cast<const __m128i*>(w + NV * 16 + 16 * v));
          w0[v] = _mm512_maskz_cvtepi32_ps(0xFFFF, _mm512_maskz_cvtepi8_epi32(0xFFFF, q0));
          w1[v] = _mm512_maskz_cvtepi32_ps(0xFFFF, _mm512_maskz_cvtepi8_epi32(0xFFFF, q1));
        }
        for (int t = 0; t < NT; ++t) {
          const __m512 x0 = _mm512_set1_ps(xs[t][i]);
          for (int v = 0; v < NV; ++v) a[t][v] = _mm512_fmadd_ps(w0[v], x0, a[t][v]);
          const __m512 x1 = _mm512_set1_ps(xs[t][i + 1]);
          for (int v = 0; v < NV; ++v) a[t][v] = _mm512_fmadd_ps(w1[v], x1, a[t][v]);
        }
      }
      for (; i < in; ++i, w += NV * 16) {  // an odd last input
        __m512 wv[NV];
        for (int v = 0; v < NV; ++v) {  // maskz forms: see the bf16 branch
          const __m128i q = _mm_load_si128(reinterpret_cast<const __m128i*>(w + 16 * v));
          wv[v] = _mm512_maskz_cvtepi32_ps(0xFFFF, _mm512_maskz_cvtepi8_epi32(0xFFFF, q));
        }
        for (int t = 0; t < NT; ++t) {
          const __m512 xb = _mm512_set1_ps(xs[t][i]);
          for (int v = 0; v < NV; ++v) a[t][v] = _mm512_fmadd_ps(wv[v], xb, a[t][v]);
        }
      }
    } else {
      const float* w = l.w + off;
      for (int i = 0; i < in; ++i, w += NV * 16) {
        __m512 wv[NV];
        for (int v = 0; v < NV; ++v) _mm_prefetch(reinterpret_cast<const char*>(w + 16 * v + NV * 16 * kAhead), _MM_HINT_T0);
        for (int v = 0; v < NV; ++v) wv[v] = _mm512_load_ps(w + 16 * v);
        for (int t = 0; t < NT; ++t) {
          const __m512 xb = _mm512_set1_ps(xs[t][i]);
          for (int v = 0; v < NV; ++v) a[t][v] = _mm512_fmadd_ps(wv[v], xb, a[t][v]);
        }
      }
    }
    for (int v = 0; v < NV; ++v) {
      const int n = pn.width - 16 * v;
      const __mmask16 m = mask16(n);
      const __m512 bias = _mm512_maskz_loadu_ps(m, l.b + pn.col + 16 * v);
      const __m512 scale = l.wq ? _mm512_maskz_loadu_ps(m, l.s + pn.col + 16 * v) : _mm512_set1_ps(1.0f);
      for (int t = 0; t < NT; ++t) {
        float* yt = y + static_cast<ptrdiff_t>(t) * ldy + pn.col + 16 * v;
        __m512 r = l.wq ? _mm512_fmadd_ps(a[t][v], scale, bias) : _mm512_add_ps(a[t][v], bias);
        if (acc) r = _mm512_add_ps(_mm512_maskz_loadu_ps(m, yt), r);
        _mm512_mask_storeu_ps(yt, m, r);
      }
    }
  }
};

HDC_AVX512 void linear_avx512(const Lin& l, const float* x, int ldx, int T, float* y, int ldy, bool acc) noexcept {
  for (int p = 0; p < num_panels(l); ++p) {
    const Panel pn = panel(l, p);
    for (int t = 0; t < T; t += 4) {
      const Panel512 k{l, x + static_cast<ptrdiff_t>(t) * ldx, ldx, y + static_cast<ptrdiff_t>(t) * ldy, ldy, acc, pn,
                       panel_offset(l, p)};
      dispatch(T - t < 4 ? T - t : 4, pn.wp / 16, k);
    }
  }
}

// AVX2: 8 lanes and 16 registers. BF16: a panel is walked in slices of 16 outputs (two vectors)
// × up to four tokens; a slice is one 64-byte line of each input pair's row.
struct Slice256 {
  const Lin& l;
  const float* x;
  int ldx;
  float* y;
  int ldy;
  bool acc;
  Panel pn;
  size_t off;
  int s;  // slice: outputs [16 s, 16 s + 16) of the panel

  template <int NT, int NV>
  HDC_AVX2 void run() const noexcept {
    static_assert(NV == 2, "a slice is two 8-lane vectors");
    __m256 a[NT][2];
    for (int t = 0; t < NT; ++t) a[t][0] = a[t][1] = _mm256_setzero_ps();
    const float* xs[NT];
    for (int t = 0; t < NT; ++t) xs[t] = x + static_cast<ptrdiff_t>(t) * ldx;
    const int in = l.in;
    {
      const uint16_t* w = l.wh + off + 32 * s;  // the slice's 16 words of each input pair
      const __m256i hi_mask = _mm256_set1_epi32(static_cast<int>(0xFFFF0000u));
      int i = 0;
      for (; i + 2 <= in; i += 2, w += 2 * pn.wp) {
        __m256 w0[2], w1[2];
        for (int v = 0; v < 2; ++v) {
          const __m256i raw = _mm256_load_si256(reinterpret_cast<const __m256i*>(w + 16 * v));
          w0[v] = _mm256_castsi256_ps(_mm256_slli_epi32(raw, 16));
          w1[v] = _mm256_castsi256_ps(_mm256_and_si256(raw, hi_mask));
        }
        for (int t = 0; t < NT; ++t) {
          const __m256 x0 = _mm256_broadcast_ss(xs[t] + i), x1 = _mm256_broadcast_ss(xs[t] + i + 1);
          for (int v = 0; v < 2; ++v) a[t][v] = _mm256_fmadd_ps(w0[v], x0, a[t][v]);
          for (int v = 0; v < 2; ++v) a[t][v] = _mm256_fmadd_ps(w1[v], x1, a[t][v]);
        }
      }
      if (i < in) {
        for (int v = 0; v < 2; ++v) {
          const __m256i raw = _mm256_load_si256(reinterpret_cast<const __m256i*>(w + 16 * v));
          const __m256 w0 = _mm256_castsi256_ps(_mm256_slli_epi32(raw, 16));
          for (int t = 0; t < NT; ++t) a[t][v] = _mm256_fmadd_ps(w0, _mm256_broadcast_ss(xs[t] + i), a[t][v]);
        }
      }
    }
    // The bf16 words of a slice hold outputs 0..7 in the first vector and 8..15 in the second.
    alignas(32) float r[NT][16];
    for (int t = 0; t < NT; ++t) {
      _mm256_store_ps(r[t], a[t][0]);
      _mm256_store_ps(r[t] + 8, a[t][1]);
    }
    const int c0 = pn.col + 16 * s, n = pn.width - 16 * s < 16 ? pn.width - 16 * s : 16;
    for (int t = 0; t < NT; ++t)
      for (int c = 0; c < n; ++c) store(y + static_cast<ptrdiff_t>(t) * ldy + c0 + c, r[t][c] + l.b[c0 + c], acc);
  }
};

// AVX2 float32: all of a panel's outputs × one token (NV8 accumulators), over chunks of kChunk
// inputs, so a chunk (16 KB) comes from memory for the first token and from L1 for the others;
// walking the panel in 16-output slices instead reads one line in four per pass and runs ~10×
// slower. part[t] carries each token's sums from chunk to chunk.
constexpr int kChunk = 64;
template <int NV8>
HDC_AVX2 void panel_f32_avx2(const float* w, int in, int wp, const float* x, int ldx, int nt,
                             float (*part)[kPanel]) noexcept {
  for (int t = 0; t < nt; ++t)
    for (int v = 0; v < NV8; ++v) _mm256_store_ps(part[t] + 8 * v, _mm256_setzero_ps());
  for (int i0 = 0; i0 < in; i0 += kChunk) {
    const int i1 = in - i0 < kChunk ? in : i0 + kChunk;
    for (int t = 0; t < nt; ++t) {
      __m256 a[NV8];
      for (int v = 0; v < NV8; ++v) a[v] = _mm256_load_ps(part[t] + 8 * v);
      const float* xt = x + static_cast<ptrdiff_t>(t) * ldx;
      const float* wi = w + static_cast<ptrdiff_t>(i0) * wp;
      for (int i = i0; i < i1; ++i, wi += wp) {
        const __m256 xb = _mm256_broadcast_ss(xt + i);
        for (int v = 0; v < NV8; ++v) a[v] = _mm256_fmadd_ps(_mm256_load_ps(wi + 8 * v), xb, a[v]);
      }
      for (int v = 0; v < NV8; ++v) _mm256_store_ps(part[t] + 8 * v, a[v]);
    }
  }
}

// AVX2 int8: the chunked walk above, but each widened weight vector serves two tokens: groups
// of G ≤ 4 vectors (up to 32 outputs) × 2 tokens keep 8 accumulators, G weights and 2
// broadcasts in the 16 registers; widening (sign-extend + convert, two ops per 8 weights)
// otherwise costs as much as the FMAs. The chunk's 4 KB stays in L1 across the groups.
template <int G, int NT>
HDC_AVX2 inline void group_i8_avx2(const int8_t* w, int i0, int i1, int wp, const float* x, int ldx,
                                   float* part0, float* part1) noexcept {
  __m256 a[NT][G];
  float* part[2] = {part0, part1};
  for (int t = 0; t < NT; ++t)
    for (int v = 0; v < G; ++v) a[t][v] = _mm256_load_ps(part[t] + 8 * v);
  const int8_t* wi = w + static_cast<ptrdiff_t>(i0) * wp;
  for (int i = i0; i < i1; ++i, wi += wp) {
    __m256 wv[G];
    for (int v = 0; v < G; ++v)
      wv[v] = _mm256_cvtepi32_ps(_mm256_cvtepi8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(wi + 8 * v))));
    for (int t = 0; t < NT; ++t) {
      const __m256 xb = _mm256_broadcast_ss(x + static_cast<ptrdiff_t>(t) * ldx + i);
      for (int v = 0; v < G; ++v) a[t][v] = _mm256_fmadd_ps(wv[v], xb, a[t][v]);
    }
  }
  for (int t = 0; t < NT; ++t)
    for (int v = 0; v < G; ++v) _mm256_store_ps(part[t] + 8 * v, a[t][v]);
}
template <int NV8>
HDC_AVX2 void panel_i8_avx2(const int8_t* w, int in, int wp, const float* x, int ldx, int nt,
                            float (*part)[kPanel]) noexcept {
  constexpr int G = NV8 > 4 ? NV8 / 2 : NV8;  // NV8 2, 4, 6, 8 -> groups of 2, 4, 3, 4
  for (int t = 0; t < nt; ++t)
    for (int v = 0; v < NV8; ++v) _mm256_store_ps(part[t] + 8 * v, _mm256_setzero_ps());
  for (int i0 = 0; i0 < in; i0 += kChunk) {
    const int i1 = in - i0 < kChunk ? in : i0 + kChunk;
    for (int g = 0; g < NV8; g += G)
      for (int t = 0; t < nt; t += 2) {
        const float* xt = x + static_cast<ptrdiff_t>(t) * ldx;
        if (nt - t >= 2)
          group_i8_avx2<G, 2>(w + 8 * g, i0, i1, wp, xt, ldx, part[t] + 8 * g, part[t + 1] + 8 * g);
        else
          group_i8_avx2<G, 1>(w + 8 * g, i0, i1, wp, xt, ldx, part[t] + 8 * g, nullptr);
      }
  }
}

HDC_AVX2 void linear_avx2(const Lin& l, const float* x, int ldx, int T, float* y, int ldy, bool acc) noexcept {
  for (int p = 0; p < num_panels(l); ++p) {
    const Panel pn = panel(l, p);
    if (l.wh) {
      for (int s = 0; s < pn.wp / 16; ++s)
        for (int t = 0; t < T; t += 4) {
          const Slice256 k{l, x + static_cast<ptrdiff_t>(t) * ldx, ldx, y + static_cast<ptrdiff_t>(t) * ldy, ldy, acc,
                           pn, panel_offset(l, p), s};
          dispatch_nt<2>(T - t < 4 ? T - t : 4, k);
        }
      continue;
    }
    const size_t off = panel_offset(l, p);
    for (int t0 = 0; t0 < T; t0 += 4) {
      const int nt = T - t0 < 4 ? T - t0 : 4;
      const float* xt = x + static_cast<ptrdiff_t>(t0) * ldx;
      alignas(32) float part[4][kPanel];
      if (l.wq) {
        const int8_t* w = l.wq + off;
        switch (pn.wp / 8) {
          case 8: panel_i8_avx2<8>(w, l.in, pn.wp, xt, ldx, nt, part); break;
          case 6: panel_i8_avx2<6>(w, l.in, pn.wp, xt, ldx, nt, part); break;
          case 4: panel_i8_avx2<4>(w, l.in, pn.wp, xt, ldx, nt, part); break;
          default: panel_i8_avx2<2>(w, l.in, pn.wp, xt, ldx, nt, part); break;
        }
      } else {
        const float* w = l.w + off;
        switch (pn.wp / 8) {
          case 8: panel_f32_avx2<8>(w, l.in, pn.wp, xt, ldx, nt, part); break;
          case 6: panel_f32_avx2<6>(w, l.in, pn.wp, xt, ldx, nt, part); break;
          case 4: panel_f32_avx2<4>(w, l.in, pn.wp, xt, ldx, nt, part); break;
          default: panel_f32_avx2<2>(w, l.in, pn.wp, xt, ldx, nt, part); break;
        }
      }
      for (int t = 0; t < nt; ++t)
        for (int c = 0; c < pn.width; ++c)
          store(y + static_cast<ptrdiff_t>(t0 + t) * ldy + pn.col + c, finish(l, pn.col + c, part[t][c]), acc);
    }
  }
}

// The GELU of gelu_generic with Eigen's erf (SpecialFunctionsImpl.h, generic_fast_erf_float: a
// 13/8-degree rational function of x clamped to [-4, 4]) at the kernel's width, Horner with FMA.
constexpr float kErfP[] = {-2.72614225801306e-10f, 2.77068142495902e-08f, -2.10102402082508e-06f,
                           -5.69250639462346e-05f, -7.34990630326855e-04f, -2.95459980854025e-03f,
                           -1.60960333262415e-02f};  // x^13 .. x^1
constexpr float kErfQ[] = {-1.45660718464996e-05f, -2.13374055278905e-04f, -1.68282697438203e-03f,
                           -7.37332916720468e-03f, -1.42647390514189e-02f};  // x^8 .. x^0
HDC_AVX512 inline __m512 gelu16(__m512 a) noexcept {
  // maskz forms: the plain ones pass _mm512_undefined_ps() that GCC 12 flags (-Wuninitialized).
  const __m512 x = _mm512_maskz_max_ps(
      0xFFFF, _mm512_maskz_min_ps(0xFFFF, _mm512_mul_ps(a, _mm512_set1_ps(static_cast<float>(M_SQRT1_2))), _mm512_set1_ps(4.f)),
      _mm512_set1_ps(-4.f));
  const __m512 x2 = _mm512_mul_ps(x, x);
  __m512 p = _mm512_set1_ps(kErfP[0]), q = _mm512_set1_ps(kErfQ[0]);
  for (int k = 1; k < 7; ++k) p = _mm512_fmadd_ps(x2, p, _mm512_set1_ps(kErfP[k]));
  for (int k = 1; k < 5; ++k) q = _mm512_fmadd_ps(x2, q, _mm512_set1_ps(kErfQ[k]));
  const __m512 erf = _mm512_div_ps(_mm512_mul_ps(x, p), q);
  return _mm512_mul_ps(_mm512_mul_ps(_mm512_set1_ps(0.5f), a), _mm512_add_ps(_mm512_set1_ps(1.0f), erf));
}
HDC_AVX2 inline __m256 gelu8(__m256 a) noexcept {
  const __m256 x = _mm256_max_ps(_mm256_min_ps(_mm256_mul_ps(a, _mm256_set1_ps(static_cast<float>(M_SQRT1_2))),
                                               _mm256_set1_ps(4.f)), _mm256_set1_ps(-4.f));
  const __m256 x2 = _mm256_mul_ps(x, x);
  __m256 p = _mm256_set1_ps(kErfP[0]), q = _mm256_set1_ps(kErfQ[0]);
  for (int k = 1; k < 7; ++k) p = _mm256_fmadd_ps(x2, p, _mm256_set1_ps(kErfP[k]));
  for (int k = 1; k < 5; ++k) q = _mm256_fmadd_ps(x2, q, _mm256_set1_ps(kErfQ[k]));
  const __m256 erf = _mm256_div_ps(_mm256_mul_ps(x, p), q);
  return _mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(0.5f), a), _mm256_add_ps(_mm256_set1_ps(1.0f), erf));
}
HDC_AVX512 void gelu_avx512(float* x, int n) noexcept {
  for (int i = 0; i < n; i += 16) {
    const __mmask16 m = mask16(n - i);
    _mm512_mask_storeu_ps(x + i, m, gelu16(_mm512_maskz_loadu_ps(m, x + i)));
  }
}
HDC_AVX2 void gelu_avx2(float* x, int n) noexcept {
  int i = 0;
  for (; i + 8 <= n; i += 8) _mm256_storeu_ps(x + i, gelu8(_mm256_loadu_ps(x + i)));
  if (i < n) gelu_generic(x + i, n - i);
}

// Horizontal sums and max (GCC 12's _mm512_reduce_* pass _mm256_undefined_pd() that it flags).
HDC_AVX512 inline __m256 low256(__m512 x) noexcept {  // GCC 12's cast passes undefined too
  return _mm256_castpd_ps(_mm512_maskz_extractf64x4_pd(0xF, _mm512_castps_pd(x), 0));
}
HDC_AVX512 inline __m256 high256(__m512 x) noexcept {
  return _mm256_castpd_ps(_mm512_maskz_extractf64x4_pd(0xF, _mm512_castps_pd(x), 1));
}
HDC_AVX512 inline double hsum(__m512d x) noexcept {
  const __m256d s = _mm256_add_pd(_mm512_maskz_extractf64x4_pd(0xF, x, 0), _mm512_maskz_extractf64x4_pd(0xF, x, 1));
  const __m128d t = _mm_add_pd(_mm256_castpd256_pd128(s), _mm256_extractf128_pd(s, 1));
  return _mm_cvtsd_f64(_mm_add_sd(t, _mm_unpackhi_pd(t, t)));
}
HDC_AVX512 inline float hsum(__m512 x) noexcept {
  const __m256 s = _mm256_add_ps(low256(x), high256(x));
  __m128 t = _mm_add_ps(_mm256_castps256_ps128(s), _mm256_extractf128_ps(s, 1));
  t = _mm_add_ps(t, _mm_movehl_ps(t, t));
  return _mm_cvtss_f32(_mm_add_ss(t, _mm_movehdup_ps(t)));
}
HDC_AVX512 inline float hmax(__m512 x) noexcept {
  const __m256 s = _mm256_max_ps(low256(x), high256(x));
  __m128 t = _mm_max_ps(_mm256_castps256_ps128(s), _mm256_extractf128_ps(s, 1));
  t = _mm_max_ps(t, _mm_movehl_ps(t, t));
  return _mm_cvtss_f32(_mm_max_ss(t, _mm_movehdup_ps(t)));
}

// maskz forms throughout: see Panel512's bf16 branch.
// G rows go through each pass together (their serial sums overlap): 16 floats per step,
// widened to two 8-double vectors (masked lanes are 0, and masked out of the variance);
// normalisation in float with one FMA for g, b.
template <int G>
HDC_AVX512 inline void layer_norm_rows(const float* g, const float* b, int d, const float* x, int ld,
                                       float* y) noexcept {
  __m512d s0[G], s1[G];
  for (int r = 0; r < G; ++r) s0[r] = s1[r] = _mm512_setzero_pd();
  for (int i = 0; i < d; i += 16)
    for (int r = 0; r < G; ++r) {
      const __m512 v = _mm512_maskz_loadu_ps(mask16(d - i), x + static_cast<ptrdiff_t>(r) * ld + i);
      s0[r] = _mm512_add_pd(s0[r], _mm512_maskz_cvtps_pd(0xFF, low256(v)));
      s1[r] = _mm512_add_pd(s1[r], _mm512_maskz_cvtps_pd(0xFF, high256(v)));
    }
  double mean[G];
  __m512d mv[G];
  for (int r = 0; r < G; ++r) {
    mean[r] = hsum(_mm512_add_pd(s0[r], s1[r])) / d;
    mv[r] = _mm512_set1_pd(mean[r]);
    s0[r] = s1[r] = _mm512_setzero_pd();
  }
  for (int i = 0; i < d; i += 16) {
    const __mmask16 m = mask16(d - i);
    for (int r = 0; r < G; ++r) {
      const __m512 v = _mm512_maskz_loadu_ps(m, x + static_cast<ptrdiff_t>(r) * ld + i);
      const __m512d e0 = _mm512_maskz_sub_pd(static_cast<__mmask8>(m), _mm512_maskz_cvtps_pd(0xFF, low256(v)), mv[r]);
      const __m512d e1 = _mm512_maskz_sub_pd(static_cast<__mmask8>(m >> 8), _mm512_maskz_cvtps_pd(0xFF, high256(v)), mv[r]);
      s0[r] = _mm512_fmadd_pd(e0, e0, s0[r]);
      s1[r] = _mm512_fmadd_pd(e1, e1, s1[r]);
    }
  }
  __m512 inv[G], mf[G];
  for (int r = 0; r < G; ++r) {
    const double var = hsum(_mm512_add_pd(s0[r], s1[r])) / d;
    inv[r] = _mm512_set1_ps(static_cast<float>(1.0 / std::sqrt(var + 1e-5)));
    mf[r] = _mm512_set1_ps(static_cast<float>(mean[r]));
  }
  for (int i = 0; i < d; i += 16) {
    const __mmask16 m = mask16(d - i);
    const __m512 gv = _mm512_maskz_loadu_ps(m, g + i), bv = _mm512_maskz_loadu_ps(m, b + i);
    for (int r = 0; r < G; ++r) {
      const ptrdiff_t o = static_cast<ptrdiff_t>(r) * ld + i;
      const __m512 n = _mm512_mul_ps(_mm512_sub_ps(_mm512_maskz_loadu_ps(m, x + o), mf[r]), inv[r]);
      _mm512_mask_storeu_ps(y + o, m, _mm512_fmadd_ps(n, gv, bv));
    }
  }
}

HDC_AVX512 void layer_norm_avx512(const float* g, const float* b, int d, const float* x, int ld, int T,
                                  float* y) noexcept {
  int t = 0;
  for (; t + 4 <= T; t += 4)
    layer_norm_rows<4>(g, b, d, x + static_cast<ptrdiff_t>(t) * ld, ld, y + static_cast<ptrdiff_t>(t) * ld);
  for (; t < T; ++t)
    layer_norm_rows<1>(g, b, d, x + static_cast<ptrdiff_t>(t) * ld, ld, y + static_cast<ptrdiff_t>(t) * ld);
}

// e^x to ~1 ulp (Cephes expf): x = n ln2 + r with |r| <= ln2 / 2, e^r by a degree-7
// polynomial, 2^n by vscalefps; x is clamped to [-87.3, 88.7] (softmax arguments are <= 0).
HDC_AVX512 inline __m512 exp16(__m512 x) noexcept {
  x = _mm512_maskz_max_ps(0xFFFF, _mm512_maskz_min_ps(0xFFFF, x, _mm512_set1_ps(88.7228f)), _mm512_set1_ps(-87.3365f));
  const __m512 n = _mm512_maskz_roundscale_ps(0xFFFF, _mm512_mul_ps(x, _mm512_set1_ps(1.44269504088896341f)),
                                        _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m512 r = _mm512_fnmadd_ps(n, _mm512_set1_ps(0.693359375f), x);
  r = _mm512_fnmadd_ps(n, _mm512_set1_ps(-2.12194440e-4f), r);
  __m512 p = _mm512_set1_ps(1.9875691500e-4f);
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.3981999507e-3f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(8.3334519073e-3f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(4.1665795894e-2f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.6666665459e-1f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(5.0000001201e-1f));
  const __m512 e = _mm512_add_ps(_mm512_fmadd_ps(p, _mm512_mul_ps(r, r), r), _mm512_set1_ps(1.0f));
  return _mm512_maskz_scalef_ps(0xFFFF, e, n);
}

// The scores of one (query, head) stay in one register (key j in lane j, up to 16 keys; more go
// to attention_generic): storing them and loading them back as a vector stalls store forwarding.
// G heads go through each step together, so their dependency chains (horizontal sums, max,
// exp, division) overlap. Dot products and the weighted sum of V take 16 columns at a time.
template <int G>
HDC_AVX512 inline void attention_heads(const float* qi, const float* k, const float* v, int ldkv, int n, int dh,
                                       int h0, float* oi) noexcept {
  const __mmask16 keys = mask16(n);
  const __m512 scale = _mm512_set1_ps(static_cast<float>(1.0 / std::sqrt(static_cast<double>(dh))));
  __m512 sc[G], p[G];
  for (int g = 0; g < G; ++g) sc[g] = _mm512_setzero_ps();
  for (int j = 0; j < n; ++j) {
    const float* kj = k + static_cast<ptrdiff_t>(j) * ldkv;
    for (int g = 0; g < G; ++g) {
      const int off = (h0 + g) * dh;
      __m512 acc = _mm512_setzero_ps();
      for (int c = 0; c < dh; c += 16) {
        const __mmask16 m = mask16(dh - c);
        acc = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(m, qi + off + c), _mm512_maskz_loadu_ps(m, kj + off + c), acc);
      }
      sc[g] = _mm512_mask_mov_ps(sc[g], static_cast<__mmask16>(1u << j), _mm512_set1_ps(hsum(acc)));
    }
  }
  for (int g = 0; g < G; ++g) {
    sc[g] = _mm512_mul_ps(sc[g], scale);
    const __m512 mx = _mm512_set1_ps(hmax(_mm512_mask_mov_ps(_mm512_set1_ps(-INFINITY), keys, sc[g])));
    p[g] = _mm512_maskz_mov_ps(keys, exp16(_mm512_sub_ps(sc[g], mx)));
  }
  for (int g = 0; g < G; ++g) p[g] = _mm512_div_ps(p[g], _mm512_set1_ps(hsum(p[g])));
  for (int c = 0; c < dh; c += 16) {
    const __mmask16 m = mask16(dh - c);
    __m512 acc[G];
    for (int g = 0; g < G; ++g) acc[g] = _mm512_setzero_ps();
    for (int j = 0; j < n; ++j) {
      const float* vj = v + static_cast<ptrdiff_t>(j) * ldkv + c;
      const __m512i lane = _mm512_set1_epi32(j);
      for (int g = 0; g < G; ++g)
        acc[g] = _mm512_fmadd_ps(_mm512_maskz_permutexvar_ps(0xFFFF, lane, p[g]),
                                 _mm512_maskz_loadu_ps(m, vj + (h0 + g) * dh), acc[g]);
    }
    for (int g = 0; g < G; ++g) _mm512_mask_storeu_ps(oi + (h0 + g) * dh + c, m, acc[g]);
  }
}

HDC_AVX512 void attention_avx512(const AttentionShape& a, const float* q, int ldq, const float* k, const float* v,
                                 int ldkv, float* o, int ldo, float* s) noexcept {
  if (a.S > 16) return attention_generic(a, q, ldq, k, v, ldkv, o, ldo, s);
  for (int i = 0; i < a.T; ++i) {
    const float* qi = q + static_cast<ptrdiff_t>(i) * ldq;
    float* oi = o + static_cast<ptrdiff_t>(i) * ldo;
    const int n = a.causal ? std::min(i + 1, a.S) : a.S;
    int h = 0;
    for (; h + 4 <= a.H; h += 4) attention_heads<4>(qi, k, v, ldkv, n, a.dh, h, oi);
    for (; h < a.H; ++h) attention_heads<1>(qi, k, v, ldkv, n, a.dh, h, oi);
  }
}
#endif

#ifdef HDC_HAVE_NEON_KERNEL
// NEON: 4 lanes, 32 registers. The walk of the AVX2 float32 kernel: all of a panel's outputs
// (up to 16 vectors of accumulators) × one token over chunks of kChunkNeon inputs, so a chunk
// comes from memory for the first token and from L1 for the others. The three packings differ
// only in how a row of weights becomes float32 vectors (Row* below); per output the products
// are added in input order with FMA in all three, so BF16 gives the float32 result bitwise.
constexpr int kChunkNeon = 64;  // inputs: 16 KB of a full float32 panel (8 KB BF16, 4 KB INT8)
struct RowF32 {
  const float* w;
  int wp;
  template <int NV4>
  void fma(int i0, int i1, const float* xt, float32x4_t (&a)[NV4]) const noexcept {
    const float* wi = w + static_cast<ptrdiff_t>(i0) * wp;
    for (int i = i0; i < i1; ++i, wi += wp) {
      const float32x4_t xb = vdupq_n_f32(xt[i]);
      for (int v = 0; v < NV4; ++v) a[v] = vfmaq_f32(a[v], vld1q_f32(wi + 4 * v), xb);
    }
  }
};
// INT8: 16 outputs of one input are one 16-byte load, sign-extended twice and converted.
struct RowI8 {
  const int8_t* w;
  int wp;
  template <int NV4>
  void fma(int i0, int i1, const float* xt, float32x4_t (&a)[NV4]) const noexcept {
    static_assert(NV4 % 4 == 0, "rows are padded to 16 outputs");
    const int8_t* wi = w + static_cast<ptrdiff_t>(i0) * wp;
    for (int i = i0; i < i1; ++i, wi += wp) {
      const float32x4_t xb = vdupq_n_f32(xt[i]);
      for (int g = 0; g < NV4 / 4; ++g) {
        const int8x16_t q = vld1q_s8(wi + 16 * g);
        const int16x8_t lo = vmovl_s8(vget_low_s8(q)), hi = vmovl_s8(vget_high_s8(q));
        const int32x4_t q4[4] = {vmovl_s16(vget_low_s16(lo)), vmovl_s16(vget_high_s16(lo)),
                                 vmovl_s16(vget_low_s16(hi)), vmovl_s16(vget_high_s16(hi))};
        for (int k = 0; k < 4; ++k) a[4 * g + k] = vfmaq_f32(a[4 * g + k], vcvtq_f32_s32(q4[k]), xb);
      }
    }
  }
};
// BF16: one load of a pair row gives inputs 2k (low halves, shifted up) and 2k+1 (high halves,
// masked). Chunks start at even inputs, so a pair is never split.
struct RowBF16 {
  const uint32_t* w;
  int wp;
  template <int NV4>
  void fma(int i0, int i1, const float* xt, float32x4_t (&a)[NV4]) const noexcept {
    const uint32x4_t hi_mask = vdupq_n_u32(0xFFFF0000u);
    const uint32_t* wk = w + static_cast<ptrdiff_t>(i0 / 2) * wp;
    int i = i0;
    for (; i + 2 <= i1; i += 2, wk += wp) {
      const float32x4_t x0 = vdupq_n_f32(xt[i]), x1 = vdupq_n_f32(xt[i + 1]);
      for (int v = 0; v < NV4; ++v) {
        const uint32x4_t raw = vld1q_u32(wk + 4 * v);
        a[v] = vfmaq_f32(a[v], vreinterpretq_f32_u32(vshlq_n_u32(raw, 16)), x0);
        a[v] = vfmaq_f32(a[v], vreinterpretq_f32_u32(vandq_u32(raw, hi_mask)), x1);
      }
    }
    if (i < i1) {  // odd input count: the last pair's upper halves are padding
      const float32x4_t x0 = vdupq_n_f32(xt[i]);
      for (int v = 0; v < NV4; ++v)
        a[v] = vfmaq_f32(a[v], vreinterpretq_f32_u32(vshlq_n_u32(vld1q_u32(wk + 4 * v), 16)), x0);
    }
  }
};

template <int NV4, typename Row>
void panel_neon(const Row& row, int in, const float* x, int ldx, int nt, float (*part)[kPanel]) noexcept {
  for (int t = 0; t < nt; ++t)
    for (int v = 0; v < NV4; ++v) vst1q_f32(part[t] + 4 * v, vdupq_n_f32(0.0f));
  for (int i0 = 0; i0 < in; i0 += kChunkNeon) {
    const int i1 = in - i0 < kChunkNeon ? in : i0 + kChunkNeon;
    for (int t = 0; t < nt; ++t) {
      float32x4_t a[NV4];
      for (int v = 0; v < NV4; ++v) a[v] = vld1q_f32(part[t] + 4 * v);
      const float* xt = x + static_cast<ptrdiff_t>(t) * ldx;
      row.template fma<NV4>(i0, i1, xt, a);
      for (int v = 0; v < NV4; ++v) vst1q_f32(part[t] + 4 * v, a[v]);
    }
  }
}

template <typename Row>
void panel_neon_width(const Row& row, int wp, int in, const float* x, int ldx, int nt, float (*part)[kPanel]) noexcept {
  switch (wp / 4) {
    case 16: panel_neon<16>(row, in, x, ldx, nt, part); break;
    case 12: panel_neon<12>(row, in, x, ldx, nt, part); break;
    case 8: panel_neon<8>(row, in, x, ldx, nt, part); break;
    default: panel_neon<4>(row, in, x, ldx, nt, part); break;
  }
}

void linear_neon(const Lin& l, const float* x, int ldx, int T, float* y, int ldy, bool acc) noexcept {
  for (int p = 0; p < num_panels(l); ++p) {
    const Panel pn = panel(l, p);
    const size_t off = panel_offset(l, p);
    for (int t0 = 0; t0 < T; t0 += 4) {
      const int nt = T - t0 < 4 ? T - t0 : 4;
      const float* xt = x + static_cast<ptrdiff_t>(t0) * ldx;
      float part[4][kPanel];
      if (l.wh)
        panel_neon_width(RowBF16{reinterpret_cast<const uint32_t*>(l.wh + off), pn.wp}, pn.wp, l.in, xt, ldx, nt, part);
      else if (l.wq)
        panel_neon_width(RowI8{l.wq + off, pn.wp}, pn.wp, l.in, xt, ldx, nt, part);
      else
        panel_neon_width(RowF32{l.w + off, pn.wp}, pn.wp, l.in, xt, ldx, nt, part);
      for (int t = 0; t < nt; ++t)
        for (int c = 0; c < pn.width; ++c)
          store(y + static_cast<ptrdiff_t>(t0 + t) * ldy + pn.col + c, finish(l, pn.col + c, part[t][c]), acc);
    }
  }
}
#endif

}  // namespace

GeluFn gelu_kernel(Kernel k) noexcept {
#ifdef HDC_HAVE_AVX2_KERNEL
  if (k == Kernel::Avx512 || (k == Kernel::Auto && kernel_supported(Kernel::Avx512))) return gelu_avx512;
  if (k == Kernel::Avx2 || (k == Kernel::Auto && kernel_supported(Kernel::Avx2))) return gelu_avx2;
#endif
  (void)k;
  return gelu_generic;
}

LayerNormFn layer_norm_kernel(Kernel k) noexcept {
#ifdef HDC_HAVE_AVX2_KERNEL
  if (k == Kernel::Avx512 || (k == Kernel::Auto && kernel_supported(Kernel::Avx512))) return layer_norm_avx512;
#endif
  (void)k;
  return layer_norm_generic;  // AVX2 and NEON too: a few % of their tick
}

AttentionFn attention_kernel(Kernel k) noexcept {
#ifdef HDC_HAVE_AVX2_KERNEL
  if (k == Kernel::Avx512 || (k == Kernel::Auto && kernel_supported(Kernel::Avx512))) return attention_avx512;
#endif
  (void)k;
  return attention_generic;
}

LinearFn linear_kernel(Kernel k) noexcept {
#ifdef HDC_HAVE_AVX2_KERNEL
  if (k == Kernel::Avx512 || (k == Kernel::Auto && kernel_supported(Kernel::Avx512))) return linear_avx512;
  if (k == Kernel::Avx2 || (k == Kernel::Auto && kernel_supported(Kernel::Avx2))) return linear_avx2;
#endif
#ifdef HDC_HAVE_NEON_KERNEL
  if (k == Kernel::Neon || k == Kernel::Auto) return linear_neon;
#endif
  (void)k;
  return linear_generic;
}

}  // namespace detail

Kernel resolve_kernel(Kernel k) noexcept {
  if (k != Kernel::Auto) return k;
  if (kernel_supported(Kernel::Avx512)) return Kernel::Avx512;
  if (kernel_supported(Kernel::Avx2)) return Kernel::Avx2;
  if (kernel_supported(Kernel::Neon)) return Kernel::Neon;
  return Kernel::Generic;
}

const char* kernel_name(Kernel k) noexcept {
  switch (k) {
    case Kernel::Auto: return "auto";
    case Kernel::Generic: return "generic";
    case Kernel::Avx2: return "avx2";
    case Kernel::Avx512: return "avx512";
    case Kernel::Neon: return "neon";
  }
  return "?";
}

bool kernel_supported(Kernel k) noexcept {
  switch (k) {
    case Kernel::Auto:
    case Kernel::Generic: return true;
    case Kernel::Avx2:
#ifdef HDC_HAVE_AVX2_KERNEL
      __builtin_cpu_init();
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
      return false;
#endif
    case Kernel::Avx512:
#ifdef HDC_HAVE_AVX2_KERNEL
      __builtin_cpu_init();
      return __builtin_cpu_supports("avx512f");
#else
      return false;
#endif
    case Kernel::Neon:
#ifdef HDC_HAVE_NEON_KERNEL
      return true;
#else
      return false;
#endif
  }
  return false;
}

}  // namespace hdc
