// Force-included in every TU of hdc_nomalloc_tests (before Eigen): Eigen's asserts throw, so a
// heap allocation with the runtime malloc guard off is a catchable, reported failure even in
// a Release (NDEBUG) build.
#pragma once
#ifdef __cplusplus
#include <stdexcept>
namespace hdc_test {
struct EigenAssert : std::logic_error {
  using std::logic_error::logic_error;
};
}  // namespace hdc_test
#define eigen_assert(x) \
  do {                  \
    if (!(x)) throw ::hdc_test::EigenAssert("Eigen assertion failed: " #x); \
  } while (false)
#endif
