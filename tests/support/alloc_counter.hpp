// Counts heap allocations (every call into the malloc family, which operator new and Eigen's
// aligned_malloc both reach), so a test can prove that a block of code allocates nothing.
//
//   pnmpc::test::AllocationCounter counter;   // starts counting
//   solver.solve(...);
//   EXPECT_EQ(counter.count(), 0);
//
// Link tests/support/alloc_counter.cpp into the test executable (pnmpc_add_test(... SOURCES
// ${PNMPC_ALLOC_COUNTER})). Under AddressSanitizer, which owns malloc, counting is off and
// allocationCountingAvailable() is false: such tests should GTEST_SKIP().
#pragma once

#include <atomic>
#include <cstddef>

namespace pnmpc::test {

std::atomic<long>& allocationCount() noexcept;
bool allocationCountingAvailable() noexcept;

class AllocationCounter {
 public:
  AllocationCounter() noexcept : start_(allocationCount().load()) {}
  long count() const noexcept { return allocationCount().load() - start_; }

 private:
  long start_;
};

}  // namespace pnmpc::test
