#pragma once
// Work spread over a few threads. Callers that combine results keep them by
// index and combine them in index order, so that the outcome does not depend
// on the thread count.

#include <functional>

namespace ugv {

/// Runs fn(0 .. n-1), each index once, on up to `threads` threads (the
/// calling one among them), in no particular order; after all have finished,
/// rethrows the first exception any call threw.
void RunParallel(int n, int threads, const std::function<void(int)>& fn);

}  // namespace ugv
