// The linear-layer kernels of the DiT: y = x Wᵀ + b for a handful of tokens.
//
// With T <= ~8 tokens the product is memory-bound: every weight is used T times and then never
// again this call. The AVX2 kernel therefore walks W once, two rows at a time, against up to
// four token rows held in L1 (2 × 4 accumulators). It is compiled with a target attribute and
// chosen at run time, so the library builds for baseline x86-64 and still uses FMA where the
// CPU has it; the AVX-512 kernel is the same with 16 lanes and four rows at a time (16
// accumulators of its 32 registers). The generic kernel is Eigen's matrix-vector product per token. BF16 weights
// (the top half of a float32) are widened in registers: the same products, half the bytes.
#include <Eigen/Core>

#include <cstdlib>
#include <cstring>
#include <new>

#include "dit_impl.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define HDC_HAVE_AVX2_KERNEL 1
#include <immintrin.h>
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

namespace {

void linear_generic(const float* w, const float* b, int out, int ldw, const float* x, int ldx, int T, float* y,
                    int ldy, bool acc) noexcept {
  using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const Eigen::Map<const RowMat, Eigen::Aligned16> W(w, out, ldw);
  const Eigen::Map<const Eigen::VectorXf> B(b, out);
  for (int t = 0; t < T; ++t) {
    const Eigen::Map<const Eigen::VectorXf, Eigen::Aligned16> X(x + static_cast<ptrdiff_t>(t) * ldx, ldw);
    Eigen::Map<Eigen::VectorXf> Y(y + static_cast<ptrdiff_t>(t) * ldy, out);
    if (acc)
      Y.noalias() += W * X;
    else
      Y.noalias() = W * X;
    Y += B;
  }
}

inline float bf16_to_f32(uint16_t h) noexcept {
  const uint32_t bits = static_cast<uint32_t>(h) << 16;
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

void linear_bf16_generic(const uint16_t* w, const float* b, int out, int ldw, const float* x, int ldx, int T, float* y,
                         int ldy, bool acc) noexcept {
  for (int t = 0; t < T; ++t) {
    const float* xt = x + static_cast<ptrdiff_t>(t) * ldx;
    float* yt = y + static_cast<ptrdiff_t>(t) * ldy;
    for (int j = 0; j < out; ++j) {
      const uint16_t* wj = w + static_cast<ptrdiff_t>(j) * ldw;
      float s = 0.0f;
      for (int i = 0; i < ldw; ++i) s += bf16_to_f32(wj[i]) * xt[i];
      yt[j] = (acc ? yt[j] : 0.0f) + s + b[j];
    }
  }
}

#ifdef HDC_HAVE_AVX2_KERNEL
__attribute__((target("avx2,fma"))) inline __m256 load8(const float* w) noexcept { return _mm256_load_ps(w); }
__attribute__((target("avx2,fma"))) inline __m256 load8(const uint16_t* w) noexcept {
  const __m128i h = _mm_load_si128(reinterpret_cast<const __m128i*>(w));
  return _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_cvtepu16_epi32(h), 16));
}

__attribute__((target("avx2,fma"))) inline float hsum(__m256 v) noexcept {
  const __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  const __m128 h = _mm_add_ps(s, _mm_movehl_ps(s, s));
  return _mm_cvtss_f32(_mm_add_ss(h, _mm_shuffle_ps(h, h, 1)));
}

// R rows × NT tokens of accumulators; ldw is a multiple of 8 (rows are padded to 16).
template <int R, int NT, typename W>
__attribute__((target("avx2,fma"))) inline void block(const W* w, int ldw, const float* x, int ldx, float* y,
                                                      int ldy, const float* b, bool acc) noexcept {
  __m256 a[R][NT];
  for (int r = 0; r < R; ++r)
    for (int t = 0; t < NT; ++t) a[r][t] = _mm256_setzero_ps();
  for (int i = 0; i < ldw; i += 8) {
    __m256 wv[R];
    for (int r = 0; r < R; ++r) wv[r] = load8(w + static_cast<ptrdiff_t>(r) * ldw + i);
    for (int t = 0; t < NT; ++t) {
      const __m256 xv = _mm256_loadu_ps(x + static_cast<ptrdiff_t>(t) * ldx + i);
      for (int r = 0; r < R; ++r) a[r][t] = _mm256_fmadd_ps(wv[r], xv, a[r][t]);
    }
  }
  for (int t = 0; t < NT; ++t)
    for (int r = 0; r < R; ++r) {
      float* yy = y + static_cast<ptrdiff_t>(t) * ldy + r;
      const float v = hsum(a[r][t]) + b[r];
      *yy = acc ? *yy + v : v;
    }
}

template <int R, typename W>
__attribute__((target("avx2,fma"))) inline void rows(const W* w, int ldw, const float* x, int ldx, int T,
                                                     float* y, int ldy, const float* b, bool acc) noexcept {
  int t = 0;
  for (; t + 4 <= T; t += 4) block<R, 4, W>(w, ldw, x + static_cast<ptrdiff_t>(t) * ldx, ldx, y + static_cast<ptrdiff_t>(t) * ldy, ldy, b, acc);
  switch (T - t) {
    case 3: block<R, 3, W>(w, ldw, x + static_cast<ptrdiff_t>(t) * ldx, ldx, y + static_cast<ptrdiff_t>(t) * ldy, ldy, b, acc); break;
    case 2: block<R, 2, W>(w, ldw, x + static_cast<ptrdiff_t>(t) * ldx, ldx, y + static_cast<ptrdiff_t>(t) * ldy, ldy, b, acc); break;
    case 1: block<R, 1, W>(w, ldw, x + static_cast<ptrdiff_t>(t) * ldx, ldx, y + static_cast<ptrdiff_t>(t) * ldy, ldy, b, acc); break;
    default: break;
  }
}

template <typename W>
__attribute__((target("avx2,fma"))) void linear_avx2(const W* w, const float* b, int out, int ldw,
                                                      const float* x, int ldx, int T, float* y, int ldy,
                                                      bool acc) noexcept {
  int j = 0;
  for (; j + 2 <= out; j += 2) rows<2, W>(w + static_cast<ptrdiff_t>(j) * ldw, ldw, x, ldx, T, y + j, ldy, b + j, acc);
  if (j < out) rows<1, W>(w + static_cast<ptrdiff_t>(j) * ldw, ldw, x, ldx, T, y + j, ldy, b + j, acc);
}

template <typename W> inline __m512 load16(const W* w) noexcept;
template <>
__attribute__((target("avx512f,avx2,fma"))) inline __m512 load16(const float* w) noexcept { return _mm512_load_ps(w); }
template <>
__attribute__((target("avx512f,avx2,fma"))) inline __m512 load16(const uint16_t* w) noexcept {
  const __m256i h = _mm256_load_si256(reinterpret_cast<const __m256i*>(w));
  // maskz forms: the plain ones pass _mm512_undefined_epi32() that GCC 12 flags (-Wuninitialized).
  return _mm512_castsi512_ps(_mm512_maskz_slli_epi32(0xFFFF, _mm512_maskz_cvtepu16_epi32(0xFFFF, h), 16));
}

// Lane sum through memory: GCC 12's 512-bit shuffle/extract/reduce intrinsics pass
// _mm*_undefined_*() that it flags (-Wuninitialized); this runs once per output, not per weight.
__attribute__((target("avx512f,avx2,fma"))) inline float hsum512(__m512 v) noexcept {
  alignas(64) float lanes[16];
  _mm512_store_ps(lanes, v);
  return hsum(_mm256_add_ps(_mm256_load_ps(lanes), _mm256_load_ps(lanes + 8)));
}

// R rows × NT tokens of 16-lane accumulators; ldw is a multiple of 16.
template <int R, int NT, typename W>
__attribute__((target("avx512f,avx2,fma"))) inline void block512(const W* w, int ldw, const float* x, int ldx, float* y,
                                                        int ldy, const float* b, bool acc) noexcept {
  __m512 a[R][NT];
  for (int r = 0; r < R; ++r)
    for (int t = 0; t < NT; ++t) a[r][t] = _mm512_setzero_ps();
  for (int i = 0; i < ldw; i += 16) {
    __m512 wv[R];
    for (int r = 0; r < R; ++r) wv[r] = load16(w + static_cast<ptrdiff_t>(r) * ldw + i);
    for (int t = 0; t < NT; ++t) {
      const __m512 xv = _mm512_loadu_ps(x + static_cast<ptrdiff_t>(t) * ldx + i);
      for (int r = 0; r < R; ++r) a[r][t] = _mm512_fmadd_ps(wv[r], xv, a[r][t]);
    }
  }
  for (int t = 0; t < NT; ++t)
    for (int r = 0; r < R; ++r) {
      float* yy = y + static_cast<ptrdiff_t>(t) * ldy + r;
      const float v = hsum512(a[r][t]) + b[r];
      *yy = acc ? *yy + v : v;
    }
}

template <int R, typename W>
__attribute__((target("avx512f,avx2,fma"))) inline void rows512(const W* w, int ldw, const float* x, int ldx, int T, float* y,
                                                       int ldy, const float* b, bool acc) noexcept {
  int t = 0;
  for (; t + 4 <= T; t += 4) block512<R, 4, W>(w, ldw, x + static_cast<ptrdiff_t>(t) * ldx, ldx, y + static_cast<ptrdiff_t>(t) * ldy, ldy, b, acc);
  switch (T - t) {
    case 3: block512<R, 3, W>(w, ldw, x + static_cast<ptrdiff_t>(t) * ldx, ldx, y + static_cast<ptrdiff_t>(t) * ldy, ldy, b, acc); break;
    case 2: block512<R, 2, W>(w, ldw, x + static_cast<ptrdiff_t>(t) * ldx, ldx, y + static_cast<ptrdiff_t>(t) * ldy, ldy, b, acc); break;
    case 1: block512<R, 1, W>(w, ldw, x + static_cast<ptrdiff_t>(t) * ldx, ldx, y + static_cast<ptrdiff_t>(t) * ldy, ldy, b, acc); break;
    default: break;
  }
}

template <typename W>
__attribute__((target("avx512f,avx2,fma"))) void linear_avx512(const W* w, const float* b, int out, int ldw, const float* x,
                                                      int ldx, int T, float* y, int ldy, bool acc) noexcept {
  int j = 0;
  for (; j + 4 <= out; j += 4) rows512<4, W>(w + static_cast<ptrdiff_t>(j) * ldw, ldw, x, ldx, T, y + j, ldy, b + j, acc);
  switch (out - j) {
    case 3: rows512<3, W>(w + static_cast<ptrdiff_t>(j) * ldw, ldw, x, ldx, T, y + j, ldy, b + j, acc); break;
    case 2: rows512<2, W>(w + static_cast<ptrdiff_t>(j) * ldw, ldw, x, ldx, T, y + j, ldy, b + j, acc); break;
    case 1: rows512<1, W>(w + static_cast<ptrdiff_t>(j) * ldw, ldw, x, ldx, T, y + j, ldy, b + j, acc); break;
    default: break;
  }
}
#endif

}  // namespace

LinearFn linear_kernel(Kernel k) noexcept {
#ifdef HDC_HAVE_AVX2_KERNEL
  if (k == Kernel::Avx512 || (k == Kernel::Auto && kernel_supported(Kernel::Avx512))) return linear_avx512<float>;
  if (k == Kernel::Avx2 || (k == Kernel::Auto && kernel_supported(Kernel::Avx2))) return linear_avx2<float>;
#endif
  (void)k;
  return linear_generic;
}

LinearBf16Fn linear_bf16_kernel(Kernel k) noexcept {
#ifdef HDC_HAVE_AVX2_KERNEL
  if (k == Kernel::Avx512 || (k == Kernel::Auto && kernel_supported(Kernel::Avx512))) return linear_avx512<uint16_t>;
  if (k == Kernel::Avx2 || (k == Kernel::Auto && kernel_supported(Kernel::Avx2))) return linear_avx2<uint16_t>;
#endif
  (void)k;
  return linear_bf16_generic;
}

}  // namespace detail

Kernel resolve_kernel(Kernel k) noexcept {
  if (k != Kernel::Auto) return k;
  if (kernel_supported(Kernel::Avx512)) return Kernel::Avx512;
  if (kernel_supported(Kernel::Avx2)) return Kernel::Avx2;
  return Kernel::Generic;
}

const char* kernel_name(Kernel k) noexcept {
  switch (k) {
    case Kernel::Auto: return "auto";
    case Kernel::Generic: return "generic";
    case Kernel::Avx2: return "avx2";
    case Kernel::Avx512: return "avx512";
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
  }
  return false;
}

}  // namespace hdc
