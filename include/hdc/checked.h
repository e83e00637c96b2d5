// hdc/checked.h — the one checked integer conversion: wherever a value from a file, a flag or
// an API argument becomes a narrower integer (a JSON int64 into an int field, a tool's long
// into an int, a double frame count into an int), it goes through checked_int, so that
// 4294967305 is an error naming the field and the allowed range, never a silent 9.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>

#include "hdc/error.h"

namespace hdc {

namespace detail {
template <class T>
std::string int_text(T v) {
  if constexpr (std::is_signed_v<T>)
    return std::to_string(static_cast<long long>(v));
  else
    return std::to_string(static_cast<unsigned long long>(v));
}
// v compared with an integer bound without converting either side into a narrower type.
template <class A, class B>
constexpr bool int_less(A a, B b) noexcept {
  if constexpr (std::is_signed_v<A> == std::is_signed_v<B>)
    return a < b;
  else if constexpr (std::is_signed_v<A>)
    return a < 0 || static_cast<std::make_unsigned_t<A>>(a) < b;
  else
    return b >= 0 && a < static_cast<std::make_unsigned_t<B>>(b);
}
}  // namespace detail

// v as To when lo <= v <= hi (default: To's whole range); otherwise throws hdc::Error(status)
// "FIELD = V is outside [LO, HI]". From may be any integer type or a floating type (a
// non-integral or non-finite floating value is refused too).
template <class To, class From>
To checked_int(From v, const char* field, To lo = std::numeric_limits<To>::min(),
               To hi = std::numeric_limits<To>::max(), Status status = Status::InvalidArgument) {
  static_assert(std::is_integral_v<To>, "checked_int converts to an integer type");
  const auto range = [&] { return " is outside [" + detail::int_text(lo) + ", " + detail::int_text(hi) + "]"; };
  if constexpr (std::is_floating_point_v<From>) {
    if (!std::isfinite(v) || v != std::floor(v))
      throw Error(status, std::string(field) + " = " + std::to_string(v) + " is not an integer in [" +
                              detail::int_text(lo) + ", " + detail::int_text(hi) + "]");
    // Compare as long double: every 64-bit bound is exact there on x86-64 / aarch64.
    if (static_cast<long double>(v) < static_cast<long double>(lo) ||
        static_cast<long double>(v) > static_cast<long double>(hi))
      throw Error(status, std::string(field) + " = " + std::to_string(v) + range());
    return static_cast<To>(v);
  } else {
    static_assert(std::is_integral_v<From>, "checked_int converts from an integer or floating type");
    if (detail::int_less(v, lo) || detail::int_less(hi, v))
      throw Error(status, std::string(field) + " = " + detail::int_text(v) + range());
    return static_cast<To>(v);
  }
}

}  // namespace hdc
