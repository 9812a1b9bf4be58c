#pragma once
// Splitting independent work over the machine's cores with plain std::threads (facefit's
// reference machine has 2; no thread pool, as every parallel part is a few milliseconds long).

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace facefit {

namespace internal {
inline std::atomic<int>& MaxThreadsSetting() {
  static std::atomic<int> setting{0};
  return setting;
}
}  // namespace internal

// The most threads facefit's parallel parts use in this process: the machine's cores, unless
// SetMaxThreads lowered it (a batch of J jobs on C cores gives each of its processes C / J, so
// they do not compete for the same cores).
inline int MaxThreads() {
  const int cores = std::max(1u, std::thread::hardware_concurrency());
  const int setting = internal::MaxThreadsSetting().load();
  return setting > 0 ? std::min(setting, cores) : cores;
}
// `threads` >= 1 caps MaxThreads(); 0 restores the machine's cores.
inline void SetMaxThreads(int threads) {
  internal::MaxThreadsSetting().store(std::max(0, threads));
}

// Runs `work(begin, end)` over [0, count) split into one contiguous chunk per thread (at most
// MaxThreads()), using no more threads than leave `min_items_per_thread` items to each (below that,
// starting a thread costs more than it saves). The calling thread takes the first chunk. `work`
// must not throw.
template <typename Work>
void ParallelChunks(int count, int min_items_per_thread, const Work& work) {
  const int threads = std::clamp(count / std::max(1, min_items_per_thread), 1, MaxThreads());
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

// SuiteSparse 5's CHOLMOD runs the copy and assembly loops of a supernodal factorisation in
// OpenMP teams of a fixed four threads (its compile-time CHOLMOD_OMP_NUM_THREADS, a num_threads
// clause that OMP_NUM_THREADS does not override), whatever the cores and MaxThreads(). The loops
// are short and memory-bound: beside facefit's own threads (a factorisation ahead on the other
// core, two-thread solves, a batch's other jobs) the teams cost more in wake-ups than they save.
// On two cores a closed-form fit of the ICT template made 20k context switches and took 0.1-0.2 s
// longer, the Ceres twin 1.1M and 3.5-7 s longer. After this call, OpenMP teams asked for by the
// calling thread have one thread (dynamic teams, one thread wanted). It is the calling thread's
// setting, so each thread that factorises calls it. The loops write disjoint entries, so a
// factor's bits do not depend on its team's size.
void OneThreadOpenMpTeams();

}  // namespace facefit
