// What a library prints on stderr becomes warnings (core/stderr_warnings.hpp):
// each line once, named, none lost to a full pipe, this program's own lines
// passed through, a flood cut to a counted few.
#include <gtest/gtest.h>

#include <errno.h>  // program_invocation_short_name
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "auvsurvey/core/stderr_warnings.hpp"
#include "auvsurvey/core/warning.hpp"

using namespace auvsurvey;

namespace {

// Collects the warnings handed out in its scope.
struct Collected {
  Collected() {
    previous = set_warning_handler([this](const std::string& m) { messages.push_back(m); });
  }
  ~Collected() { set_warning_handler(previous); }
  std::vector<std::string> messages;
  WarningFn previous;
};

}  // namespace

TEST(StderrWarnings, EachLineBecomesOneNamedWarning) {
  Collected got;
  {
    const StderrWarnings scope("lib-a: ");
    std::fprintf(stderr, "first thing\nsecond thing\r\n\n");
    std::fputs("first thing\n", stderr);  // a repeat is printed once (warn's rule)
    const char raw[] = "written past stdio, no newline";
    ASSERT_EQ(::write(STDERR_FILENO, raw, sizeof raw - 1), static_cast<ssize_t>(sizeof raw - 1));
  }
  EXPECT_EQ(got.messages, (std::vector<std::string>{"lib-a: first thing", "lib-a: second thing",
                                                    "lib-a: written past stdio, no newline"}));
}

TEST(StderrWarnings, MoreThanAPipeHoldsIsNotLostAndAFloodIsCounted) {
  Collected got;
  {
    const StderrWarnings scope("lib-b: ");
    // 1 MB, far past a pipe's 64 kB: a pipe would block this writer.
    for (int i = 0; i < 10000; ++i) std::fprintf(stderr, "line %05d %s\n", i, std::string(90, 'x').c_str());
  }
  ASSERT_EQ(got.messages.size(), kMaxForwardedLines + 1);
  EXPECT_EQ(got.messages.front(), "lib-b: line 00000 " + std::string(90, 'x'));
  EXPECT_EQ(got.messages.back(), "lib-b: " + std::to_string(10000 - kMaxForwardedLines) +
                                     " more lines of the library's messages not shown");
}

TEST(StderrWarnings, OwnLinesPassThroughAndNestedScopesForwardOnce) {
  Collected got;
  {
    const StderrWarnings outer("outer: ");
    {
      const StderrWarnings inner("inner: ");
      std::fprintf(stderr, "from the inner call\n");
    }
    // What this program itself prints meanwhile (another thread's progress
    // or warning line) is not a library's message.
    std::fprintf(stderr, "%s: a line of our own\n", program_invocation_short_name);
  }
  EXPECT_EQ(got.messages, (std::vector<std::string>{"outer: from the inner call"}));
}

TEST(StderrWarnings, ScopesOnSeveralThreadsTakeTurns) {
  Collected got;
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([t] {
      for (int i = 0; i < 5; ++i) {
        const StderrWarnings scope("thread " + std::to_string(t) + ": ");
        std::fprintf(stderr, "message %d\n", i);
      }
    });
  for (auto& th : threads) th.join();
  ASSERT_EQ(got.messages.size(), 20u);
  for (int t = 0; t < 4; ++t)
    for (int i = 0; i < 5; ++i)
      EXPECT_NE(std::find(got.messages.begin(), got.messages.end(),
                          "thread " + std::to_string(t) + ": message " + std::to_string(i)),
                got.messages.end());
}

TEST(StderrWarnings, FinishHandsTheTextBackInsteadOfWarning) {
  Collected got;
  std::string text;
  {
    StderrWarnings scope("lib-c: ");
    std::fprintf(stderr, "why it failed\n");
    text = scope.finish();
    std::fprintf(stderr, "%s: after the scope, on stderr again\n", program_invocation_short_name);
  }
  EXPECT_EQ(text, "why it failed\n");
  EXPECT_TRUE(got.messages.empty());
  forward_text_as_warnings(text, "lib-c: ");
  EXPECT_EQ(got.messages, (std::vector<std::string>{"lib-c: why it failed"}));
}
