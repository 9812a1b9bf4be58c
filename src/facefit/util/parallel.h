#pragma once
// Splitting independent work over the machine's cores with plain std::threads (facefit's
// reference machine has 2; no thread pool, as every parallel part is a few milliseconds long).

#include <algorithm>
#include <thread>
#include <vector>

namespace facefit {

// Runs `work(begin, end)` over [0, count) split into one contiguous chunk per core, using no more
// threads than leave `min_items_per_thread` items to each (below that, starting a thread costs
// more than it saves). The calling thread takes the first chunk. `work` must not throw.
template <typename Work>
void ParallelChunks(int count, int min_items_per_thread, const Work& work) {
  const int cores = std::max(1u, std::thread::hardware_concurrency());
  const int threads = std::clamp(count / std::max(1, min_items_per_thread), 1, cores);
  if (threads == 1) {
    work(0, count);
    return;
  }
  std::vector<std::thread> pool;
  const int chunk = (count + threads - 1) / threads;
  for (int t = 1; t < threads; ++t) {
    const int begin = std::min(count, t * chunk), end = std::min(count, begin + chunk);
    pool.emplace_back([&work, begin, end] { work(begin, end); });
  }
  work(0, std::min(count, chunk));
  for (std::thread& thread : pool) thread.join();
}

}  // namespace facefit
