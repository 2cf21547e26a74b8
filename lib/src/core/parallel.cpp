#include "auvsurvey/core/parallel.hpp"

#include <sched.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

namespace auvsurvey {
namespace {

std::atomic<unsigned> configured_threads{0};

// The CPUs this process may use: its affinity mask (taskset, cgroups' cpusets,
// a batch system's binding), within a Slurm task's --cpus-per-task; the
// machine's count only where neither says. At most 16.
unsigned hardware_threads() {
  unsigned n = std::thread::hardware_concurrency();
  cpu_set_t mask;
  CPU_ZERO(&mask);
  if (::sched_getaffinity(0, sizeof mask, &mask) == 0 && CPU_COUNT(&mask) > 0)
    n = static_cast<unsigned>(CPU_COUNT(&mask));
  if (const char* slurm = std::getenv("SLURM_CPUS_PER_TASK")) {
    char* end = nullptr;
    const long cpus = std::strtol(slurm, &end, 10);
    if (end != slurm && *end == '\0' && cpus >= 1)
      n = std::min<unsigned>(n ? n : 16u, static_cast<unsigned>(std::min(cpus, 256L)));
  }
  return std::clamp(n, 1u, 16u);
}

// One set of worker threads, started as they are first needed and kept: a
// parallel_for hands them its work instead of starting threads of its own
// (a survey runs thousands of them). One job at a time: a call made while the
// pool is busy (from another thread, or from inside a body) starts its own
// threads, as every call did before. The pool is never destroyed, so that a
// process that exits while a worker waits does not wait for it.
class Pool {
 public:
  // Runs `work` on the caller and helpers - 1 pool threads; false when the
  // pool is busy (the caller then runs it some other way).
  bool run(unsigned threads, const std::function<void()>& work) {
    // A flag, not a mutex: a nested call comes from the very thread that holds it.
    bool idle = false;
    if (!busy_.compare_exchange_strong(idle, true)) return false;
    unsigned helpers = threads > 0 ? threads - 1 : 0;
    try {
      while (workers_.size() < helpers) {
        const std::size_t index = workers_.size();
        std::thread([this, index] { serve(index); }).detach();
        workers_.push_back(index);
      }
    } catch (...) {
      helpers = static_cast<unsigned>(workers_.size());  // could not start a thread: those there and the caller
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      task_ = &work;
      wanted_ = helpers;
      finished_ = 0;
      ++generation_;
    }
    wake_.notify_all();
    work();
    {
      std::unique_lock<std::mutex> lock(mutex_);
      done_.wait(lock, [&] { return finished_ == wanted_; });
      task_ = nullptr;
    }
    busy_ = false;
    return true;
  }

 private:
  void serve(std::size_t index) {
    std::size_t seen = 0;
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [&] { return generation_ != seen; });
      seen = generation_;
      if (index >= wanted_) continue;
      const std::function<void()>* task = task_;
      lock.unlock();
      (*task)();
      lock.lock();
      if (++finished_ == wanted_) done_.notify_all();
    }
  }

  std::atomic<bool> busy_{false};  // a job is running
  std::mutex mutex_;  // guards what follows
  std::condition_variable wake_, done_;
  std::vector<std::size_t> workers_;  // started so far (only the job's caller adds to it)
  const std::function<void()>* task_ = nullptr;
  std::size_t generation_ = 0;
  unsigned wanted_ = 0, finished_ = 0;
};

Pool& pool() {
  static Pool* const instance = new Pool;  // never destroyed: see above
  return *instance;
}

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
  // The caller reports progress; the pool's threads do not.
  const std::thread::id caller = std::this_thread::get_id();
  const std::function<void()> caller_or_helper = [&] { work(std::this_thread::get_id() == caller); };
  if (threads <= 1 || !pool().run(threads, caller_or_helper)) {
    std::vector<std::thread> own;
    own.reserve(threads > 0 ? threads - 1 : 0);
    try {
      for (unsigned t = 1; t < threads; ++t) own.emplace_back(work, false);
    } catch (...) {
      // Could not start a thread: the ones started and this one do the work.
    }
    work(true);
    for (auto& t : own) t.join();
  }
  if (failure) std::rethrow_exception(failure);
}

}  // namespace auvsurvey
