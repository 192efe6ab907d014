// Parallel loops over independent items.
#pragma once

#include <cstddef>
#include <functional>

namespace gf {

// Number of threads to use: `requested` if > 0, otherwise the hardware concurrency.
int ResolveThreadCount(int requested);

// Calls body(item, thread_index) for item in [0, count) on `threads` threads (thread_index in
// [0, threads)), handing items out dynamically. Items must be independent: results may only depend
// on the item index, never on which thread ran it. The first exception thrown by a body is rethrown
// after all threads stop; the remaining items are skipped.
void ParallelFor(size_t count,
                 int threads,
                 const std::function<void(size_t item, int thread)>& body);

}  // namespace gf
