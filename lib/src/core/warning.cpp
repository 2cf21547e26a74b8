#include "auvsurvey/core/warning.hpp"

#include <mutex>

namespace auvsurvey {
namespace {

std::mutex& handler_mutex() {
  static std::mutex m;
  return m;
}

WarningFn& handler() {
  static WarningFn h;
  return h;
}

}  // namespace

WarningFn set_warning_handler(WarningFn h) {
  std::lock_guard<std::mutex> lock(handler_mutex());
  std::swap(handler(), h);
  return h;
}

void warn(const std::string& message) {
  std::lock_guard<std::mutex> lock(handler_mutex());
  if (handler()) handler()(message);
}

}  // namespace auvsurvey
