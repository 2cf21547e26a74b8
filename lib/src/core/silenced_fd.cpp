#include "auvsurvey/core/silenced_fd.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>

namespace auvsurvey {
namespace {
// Whatever C and C++ buffered for the descriptor goes out before it moves.
void flush_all() {
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
}
}  // namespace

SilencedFd::SilencedFd(int fd) : fd_(fd) {
  flush_all();
  saved_ = ::dup(fd_);
  const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
  if (saved_ >= 0 && null >= 0) ::dup2(null, fd_);
  if (null >= 0) ::close(null);
}

SilencedFd::~SilencedFd() {
  flush_all();
  if (saved_ >= 0) {
    ::dup2(saved_, fd_);
    ::close(saved_);
  }
}

}  // namespace auvsurvey
