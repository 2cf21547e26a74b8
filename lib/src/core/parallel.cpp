#include "auvsurvey/core/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

namespace auvsurvey {
namespace {

std::atomic<unsigned> configured_threads{0};

unsigned hardware_threads() { return std::clamp(std::thread::hardware_concurrency(), 1u, 16u); }

}  // namespace

unsigned default_threads() {
  const unsigned n = configured_threads.load();
  return n ? n : hardware_threads();
}

void set_default_threads(unsigned threads) { configured_threads = threads; }

void parallel_for_chunks(std::size_t n, std::size_t grain, const std::function<void(std::size_t, std::size_t)>& chunk,
                         unsigned threads, const std::function<void(std::size_t)>& progress) {
  if (n == 0) return;
  grain = std::max<std::size_t>(1, grain);
  const std::size_t chunks = (n + grain - 1) / grain;
  if (threads == 0) threads = default_threads();
  threads = static_cast<unsigned>(std::min<std::size_t>(threads, chunks));

  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::atomic<std::size_t> next{0}, done{0};
  // The lowest chunk that threw: chunks after it are not started, chunks
  // before it all run, so the error rethrown is the one a serial loop meets.
  std::atomic<std::size_t> failed{kNone};
  std::mutex failure_mutex;
  std::exception_ptr failure;
  std::size_t failure_chunk = kNone;

  auto work = [&](bool report) {
    for (std::size_t c = next++; c < chunks; c = next++) {
      if (c > failed.load()) break;
      const std::size_t begin = c * grain, end = std::min(n, begin + grain);
      try {
        chunk(begin, end);
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (c < failure_chunk) {
          failure_chunk = c;
          failure = std::current_exception();
          failed = c;
        }
        break;
      }
      const std::size_t d = done += end - begin;
      if (report && progress) progress(d);
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(threads > 0 ? threads - 1 : 0);
  try {
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work, false);
  } catch (...) {
    // Could not start a thread: the ones started and this one do the work.
  }
  work(true);
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace auvsurvey
