// Counts heap allocations made by this thread through the global operator new family
// (replaced in alloc_counter.cpp), to prove that hot paths do not allocate. Eigen's own
// malloc calls are caught separately with EIGEN_RUNTIME_NO_MALLOC.
#pragma once

#include <cstddef>

namespace hdc_test {

// Number of operator-new allocations made so far on this thread.
std::size_t allocations() noexcept;

// Counts allocations between construction and count().
class AllocationScope {
 public:
  AllocationScope() noexcept : start_(allocations()) {}
  std::size_t count() const noexcept { return allocations() - start_; }

 private:
  std::size_t start_;
};

}  // namespace hdc_test
