#include "auvsurvey/core/warning.hpp"

#include <mutex>
#include <set>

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

// Every message handed out, so that each is printed and counted once.
std::set<std::string>& seen() {
  static std::set<std::string> s;
  return s;
}

}  // namespace

WarningFn set_warning_handler(WarningFn h) {
  std::lock_guard<std::mutex> lock(handler_mutex());
  std::swap(handler(), h);
  return h;
}

void warn(const std::string& message) {
  std::lock_guard<std::mutex> lock(handler_mutex());
  if (!seen().insert(message).second) return;
  if (handler()) handler()(message);
}

std::size_t warning_count() {
  std::lock_guard<std::mutex> lock(handler_mutex());
  return seen().size();
}

}  // namespace auvsurvey
