#pragma once
// Points a standard stream's file descriptor at /dev/null for a scope.
//
// Some libraries print on their own (PCL's bundled Poisson code printf()s to
// stdout, where the tools write data; libpng and libjpeg complain on stderr
// before OpenCV reports a failure), and the library must never print. This is
// process-wide: use it only around single-threaded calls into such code.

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
