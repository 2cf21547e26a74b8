#include "auvsurvey/core/stderr_warnings.hpp"

#include <errno.h>  // program_invocation_short_name
#include <sys/mman.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <mutex>

#include "auvsurvey/core/warning.hpp"

namespace auvsurvey {
namespace {

// A line longer than this is cut (a library's message is a sentence).
constexpr std::size_t kMaxLineBytes = 1000;

std::mutex& capture_mutex() {
  static std::mutex m;
  return m;
}

thread_local bool capturing = false;

void flush_all() {
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
}

void write_all(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += static_cast<std::size_t>(n);
  }
}

class Forwarder {
 public:
  explicit Forwarder(const std::string& prefix) : prefix_(prefix), own_(std::string(program_invocation_short_name) + ": ") {}
  void add(const char* data, std::size_t size) {
    for (std::size_t i = 0; i < size; ++i) {
      if (data[i] == '\n') {
        end_line();
      } else if (line_.size() < kMaxLineBytes) {
        line_ += data[i];
      } else {
        cut_ = true;
      }
    }
  }
  void finish() {
    end_line();
    if (more_ > 0)
      warn(prefix_ + std::to_string(more_) + " more line" + (more_ == 1 ? "" : "s") +
           " of the library's messages not shown");
  }

 private:
  void end_line() {
    while (!line_.empty() && (line_.back() == '\r' || line_.back() == ' ' || line_.back() == '\t')) line_.pop_back();
    if (line_.empty()) return;
    if (line_.rfind(own_, 0) == 0) {
      // This program's own line, written on another thread meanwhile.
      write_all(STDERR_FILENO, line_ + '\n');
    } else if (forwarded_ < kMaxForwardedLines) {
      ++forwarded_;
      warn(prefix_ + line_ + (cut_ ? " [...]" : ""));
    } else {
      ++more_;
    }
    line_.clear();
    cut_ = false;
  }
  std::string prefix_, own_, line_;
  bool cut_ = false;
  std::size_t forwarded_ = 0, more_ = 0;
};

}  // namespace

int make_capture_fd() { return ::memfd_create("auvsurvey-stderr", MFD_CLOEXEC); }

void forward_lines_as_warnings(int fd, const std::string& prefix) {
  if (fd < 0) return;
  Forwarder forwarder(prefix);
  char buffer[1 << 16];
  off_t at = 0;
  for (;;) {
    const ssize_t n = ::pread(fd, buffer, sizeof buffer, at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    forwarder.add(buffer, static_cast<std::size_t>(n));
    at += n;
  }
  forwarder.finish();
}

StderrWarnings::StderrWarnings(std::string prefix) : prefix_(std::move(prefix)) {
  if (capturing) return;  // the outer scope forwards
  capture_mutex().lock();
  owner_ = true;
  capturing = true;
  flush_all();
  capture_ = make_capture_fd();
  saved_ = capture_ >= 0 ? ::dup(STDERR_FILENO) : -1;
  if (saved_ < 0 || ::dup2(capture_, STDERR_FILENO) < 0) {
    if (saved_ >= 0) ::close(saved_);
    saved_ = -1;
  }
}

void forward_text_as_warnings(const std::string& text, const std::string& prefix) {
  Forwarder forwarder(prefix);
  forwarder.add(text.data(), text.size());
  forwarder.finish();
}

std::string StderrWarnings::finish() {
  std::string text;
  if (!owner_) return text;
  flush_all();
  if (saved_ >= 0) {
    ::dup2(saved_, STDERR_FILENO);
    ::close(saved_);
    saved_ = -1;
    char buffer[1 << 16];
    off_t at = 0;
    while (text.size() < sizeof buffer) {
      const ssize_t n = ::pread(capture_, buffer, sizeof buffer - text.size(), at);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      text.append(buffer, static_cast<std::size_t>(n));
      at += n;
    }
  }
  if (capture_ >= 0) ::close(capture_);
  capture_ = -1;
  owner_ = false;
  capturing = false;
  capture_mutex().unlock();
  return text;
}

StderrWarnings::~StderrWarnings() {
  if (!owner_) return;
  flush_all();
  if (saved_ >= 0) {
    ::dup2(saved_, STDERR_FILENO);
    ::close(saved_);
    forward_lines_as_warnings(capture_, prefix_);
  }
  if (capture_ >= 0) ::close(capture_);
  capturing = false;
  capture_mutex().unlock();
}

}  // namespace auvsurvey
