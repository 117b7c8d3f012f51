// Heap allocation counter for tests (alloc_counter.cpp).
#pragma once

namespace proprio::test {
void startCountingAllocations();
/// Number of heap allocations since startCountingAllocations().
long stopCountingAllocations();
/// True when Eigen's allocations (plain malloc) are counted too (not under AddressSanitizer).
bool countsMalloc();
}  // namespace proprio::test
