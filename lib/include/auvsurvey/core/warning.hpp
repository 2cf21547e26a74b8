#pragma once
// Warnings: what a user must know that does not stop the work (a map whose
// georeferencing was lost on the way). The library never prints; it hands
// each warning to one process-wide handler, which cli::Tool installs to print
// "tool: warning: ..." on stderr. With no handler, warnings are dropped.

#include <functional>
#include <string>

namespace auvsurvey {

using WarningFn = std::function<void(const std::string& message)>;

// Installs `handler` for the whole process; returns the one it replaces.
WarningFn set_warning_handler(WarningFn handler);

// Hands `message` to the handler (thread-safe).
void warn(const std::string& message);

}  // namespace auvsurvey
