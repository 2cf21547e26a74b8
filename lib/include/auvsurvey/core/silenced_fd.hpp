#pragma once
// Points a standard stream's file descriptor at /dev/null for a scope.
//
// Some libraries print on their own (PCL's bundled Poisson code printf()s its
// progress to stdout, where the tools write data), and the library must never
// print. This is process-wide: use it only around single-threaded calls into
// such code. What they print on stderr are warnings (core/stderr_warnings.hpp).

namespace auvsurvey {

class SilencedFd {
 public:
  explicit SilencedFd(int fd);  // STDOUT_FILENO or STDERR_FILENO
  ~SilencedFd();
  SilencedFd(const SilencedFd&) = delete;
  SilencedFd& operator=(const SilencedFd&) = delete;

 private:
  int fd_;
  int saved_ = -1;
};

}  // namespace auvsurvey
