#pragma once
// The library never prints. Long operations report how far they are through a
// callback; the tools draw a progress bar from it when stderr is a terminal.

#include <cstddef>
#include <functional>
#include <string>

namespace auvsurvey {

// stage: a short label ("inserting scans"); done and total count work units.
using ProgressFn = std::function<void(const std::string& stage, std::size_t done, std::size_t total)>;

inline void report_progress(const ProgressFn& progress, const std::string& stage, std::size_t done,
                   std::size_t total) {
  if (progress) progress(stage, done, total);
}

}  // namespace auvsurvey
