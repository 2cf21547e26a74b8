#pragma once
// The library's one thread pool. Work is split by index: body(i) writes its
// result at index i, so the output is the same bytes for any thread count.
// An exception thrown by a body stops the hand-out of further work and is
// rethrown on the calling thread once every worker has stopped: the one a
// serial loop would have thrown (the lowest failing index), whatever the
// schedule.

#include <cstddef>
#include <functional>

namespace auvsurvey {

// Threads used when a caller does not say: the tools' -j/--threads, else the
// CPUs the process may use (its affinity mask, as taskset or a batch system
// sets it, and at most SLURM_CPUS_PER_TASK), at most 16.
unsigned default_threads();
// 0 restores the machine's cores.
void set_default_threads(unsigned threads);

// Runs chunk(begin, end) over [0, n) in chunks of at most `grain` indices,
// in increasing order within a chunk, on `threads` threads (0: default_threads()):
// the caller and threads of one pool kept for the process (started as first
// needed), or, while that pool runs another call's work (a nested call, or one
// from another thread), threads of the call's own.
// The calling thread works too; `progress` (done indices, n) is called only
// on the calling thread.
void parallel_for_chunks(std::size_t n, std::size_t grain, const std::function<void(std::size_t, std::size_t)>& chunk,
                         unsigned threads = 0, const std::function<void(std::size_t)>& progress = {});

template <typename Body>
void parallel_for(std::size_t n, const Body& body, unsigned threads = 0, std::size_t grain = 1,
                  const std::function<void(std::size_t)>& progress = {}) {
  parallel_for_chunks(
      n, grain,
      [&body](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) body(i);
      },
      threads, progress);
}

}  // namespace auvsurvey
