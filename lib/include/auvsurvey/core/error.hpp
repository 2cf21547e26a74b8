#pragma once
// Errors the library reports to its callers. Tools turn them into the one-line
// "tool: file[:line]: message" form and an exit code (see cli/tool.hpp).

#include <stdexcept>
#include <string>

namespace auvsurvey {

// Bad data or a runtime failure (exit code 1): a file that cannot be read,
// a malformed header, a number out of range, a failed write.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message);
  Error(std::string file, const std::string& message);
  Error(std::string file, long line, const std::string& message);

  const std::string& file() const noexcept { return file_; }
  long line() const noexcept { return line_; }          // 0 when not known
  const std::string& message() const noexcept { return message_; }

 private:
  std::string file_;
  long line_ = 0;
  std::string message_;
};

// A request that makes no sense whatever the data (exit code 2): options that
// contradict each other, an output equal to an input, a value out of its domain.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// How a path is named in messages: "-" (the standard input) reads "<stdin>".
std::string display_name(const std::string& path);

}  // namespace auvsurvey
