#include "auvsurvey/core/error.hpp"

#include <utility>

namespace auvsurvey {
namespace {

std::string compose(const std::string& file, long line, const std::string& message) {
  std::string out;
  if (!file.empty()) {
    out = display_name(file);
    if (line > 0) out += ":" + std::to_string(line);
    out += ": ";
  }
  return out + message;
}

}  // namespace

Error::Error(const std::string& message) : std::runtime_error(message), message_(message) {}

Error::Error(std::string file, const std::string& message)
    : Error(std::move(file), 0, message) {}

Error::Error(std::string file, long line, const std::string& message)
    : std::runtime_error(compose(file, line, message)),
      file_(std::move(file)),
      line_(line),
      message_(message) {}

std::string display_name(const std::string& path) {
  return path == "-" ? std::string("<stdin>") : path;
}

}  // namespace auvsurvey
