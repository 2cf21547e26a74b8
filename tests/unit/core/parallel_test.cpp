#include <gtest/gtest.h>

#include <auvsurvey/core/parallel.hpp>

#include <sched.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

using namespace auvsurvey;

namespace {

// A result that depends on its index only, with work uneven enough that
// threads finish out of order.
std::vector<double> squares(std::size_t n, unsigned threads, std::size_t grain) {
  std::vector<double> out(n, -1.0);
  parallel_for(
      n,
      [&](std::size_t i) {
        double v = 0.0;
        for (std::size_t k = 0; k < (i % 7) * 40; ++k) v += std::sin(static_cast<double>(k + i));
        out[i] = static_cast<double>(i * i) + v;
      },
      threads, grain);
  return out;
}

}  // namespace

TEST(ParallelFor, SameResultForAnyThreadCountAndGrain) {
  const auto serial = squares(5000, 1, 1);
  for (unsigned threads : {2u, 3u, 8u})
    for (std::size_t grain : {1u, 7u, 64u, 10000u}) {
      const auto out = squares(5000, threads, grain);
      ASSERT_EQ(out.size(), serial.size());
      EXPECT_EQ(0, std::memcmp(out.data(), serial.data(), out.size() * sizeof(double)))
          << threads << " threads, grain " << grain;
    }
}

TEST(ParallelFor, EveryIndexExactlyOnce) {
  std::vector<std::atomic<int>> hits(10007);
  parallel_for(hits.size(), [&](std::size_t i) { ++hits[i]; }, 4, 13);
  for (std::size_t i = 0; i < hits.size(); ++i) ASSERT_EQ(1, hits[i].load()) << i;
  parallel_for(0, [&](std::size_t) { FAIL() << "no index in an empty range"; }, 4);
}

TEST(ParallelFor, UsesTheThreadsAskedFor) {
  if (std::thread::hardware_concurrency() < 1) GTEST_SKIP();
  // Each index waits until three distinct threads are in: only three
  // threads running at once get past the barrier.
  std::atomic<int> arrived{0};
  parallel_for(
      3,
      [&](std::size_t) {
        ++arrived;
        while (arrived.load() < 3) std::this_thread::yield();
      },
      3, 1);
  EXPECT_EQ(3, arrived.load());
}

TEST(ParallelFor, RethrowsTheLowestFailingIndexOnTheCaller) {
  for (unsigned threads : {1u, 2u, 5u})
    for (std::size_t grain : {1u, 16u}) {
      std::atomic<std::size_t> ran{0};
      try {
        parallel_for(
            2000,
            [&](std::size_t i) {
              ++ran;
              if (i == 1500 || i == 700 || i == 1999) throw std::runtime_error("index " + std::to_string(i));
            },
            threads, grain);
        ADD_FAILURE() << "no exception with " << threads << " threads";
      } catch (const std::runtime_error& e) {
        EXPECT_STREQ("index 700", e.what()) << threads << " threads, grain " << grain;
      }
      // Work after the failure is not handed out (a serial loop stops there).
      if (threads == 1) EXPECT_EQ(701u, ran.load());
      EXPECT_LT(ran.load(), 2000u);
    }
}

TEST(ParallelFor, ProgressOnlyOnTheCallingThreadAndIncreasing) {
  const auto caller = std::this_thread::get_id();
  std::size_t last = 0;
  bool other_thread = false, decreasing = false;
  parallel_for(
      1000, [](std::size_t) {}, 4, 10,
      [&](std::size_t done) {
        if (std::this_thread::get_id() != caller) other_thread = true;
        if (done < last) decreasing = true;
        last = done;
      });
  EXPECT_FALSE(other_thread);
  EXPECT_FALSE(decreasing);
  EXPECT_LE(last, 1000u);
}

TEST(ParallelFor, DefaultThreadsCanBeSetAndRestored) {
  const unsigned machine = default_threads();
  EXPECT_GE(machine, 1u);
  EXPECT_LE(machine, 16u);
  set_default_threads(3);
  EXPECT_EQ(3u, default_threads());
  set_default_threads(0);
  EXPECT_EQ(machine, default_threads());
}

namespace {
// How many bodies this thread has run, over the whole process.
thread_local int bodies_on_this_thread = 0;

// Runs 3 indices on 3 threads at once (each waits until all three are in) and
// says whether some thread had run a body before this call.
bool three_at_once_on_old_threads() {
  std::atomic<int> arrived{0};
  std::atomic<bool> old{false};
  parallel_for(
      3,
      [&](std::size_t) {
        if (bodies_on_this_thread++ > 0) old = true;
        ++arrived;
        while (arrived.load() < 3) std::this_thread::yield();
      },
      3, 1);
  return old.load();
}
}  // namespace

TEST(ParallelFor, ReusesItsThreadsFromCallToCall) {
  // The caller is one of the three; the other two come from the pool, and a
  // thread started afresh has run no body before.
  bodies_on_this_thread = 0;
  three_at_once_on_old_threads();
  bodies_on_this_thread = 0;  // the caller's count: only the pool's threads may carry one over
  EXPECT_TRUE(three_at_once_on_old_threads());
}

TEST(ParallelFor, NestedAndConcurrentCallsGiveTheSerialResult) {
  const auto serial = squares(300, 1, 1);
  std::vector<std::vector<double>> inner(8);
  parallel_for(
      inner.size(), [&](std::size_t i) { inner[i] = squares(300, 3, 7); }, 4, 1);
  for (const auto& v : inner) EXPECT_EQ(0, std::memcmp(v.data(), serial.data(), v.size() * sizeof(double)));
  std::vector<double> a, b;
  std::thread other([&] { a = squares(3000, 3, 5); });
  b = squares(3000, 3, 5);
  other.join();
  EXPECT_EQ(a, b);
}

TEST(ParallelFor, DefaultThreadsFollowTheAffinityMaskAndSlurm) {
  set_default_threads(0);
  cpu_set_t saved;
  ASSERT_EQ(0, sched_getaffinity(0, sizeof saved, &saved));
  cpu_set_t one;
  CPU_ZERO(&one);
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &saved)) {
      CPU_SET(c, &one);
      break;
    }
  ASSERT_EQ(0, sched_setaffinity(0, sizeof one, &one));  // as taskset -c N
  EXPECT_EQ(1u, default_threads());
  ASSERT_EQ(0, sched_setaffinity(0, sizeof saved, &saved));
  const unsigned all = default_threads();
  EXPECT_EQ(std::min(16, CPU_COUNT(&saved)), static_cast<int>(all));
  setenv("SLURM_CPUS_PER_TASK", "1", 1);  // a Slurm task of --cpus-per-task=1
  EXPECT_EQ(1u, default_threads());
  setenv("SLURM_CPUS_PER_TASK", "not a number", 1);
  EXPECT_EQ(all, default_threads());
  unsetenv("SLURM_CPUS_PER_TASK");
  EXPECT_EQ(all, default_threads());
}
