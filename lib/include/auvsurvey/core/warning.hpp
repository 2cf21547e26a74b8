#pragma once
// Warnings: what a user must know that does not stop the work (a map whose
// georeferencing was lost on the way). The library never prints; it hands
// each warning to one process-wide handler, which cli::Tool installs to print
// "tool: warning: ..." on stderr, count them in its summary, and with
// --strict exit 1 instead of writing its outputs. With no handler, warnings
// are counted only. Warnings mean the data changed on the way: a GeoTIFF tag
// GDAL ignored (and with it the georeferencing), a skipped record, a clamped
// value; never a remark on how the work went.

#include <cstddef>
#include <functional>
#include <string>

namespace auvsurvey {

using WarningFn = std::function<void(const std::string& message)>;

// Installs `handler` for the whole process; returns the one it replaces.
WarningFn set_warning_handler(WarningFn handler);

// Hands `message` to the handler (thread-safe), once: a message handed out
// before is dropped (GDAL repeats a tag's warning for every read of it).
void warn(const std::string& message);

// How many distinct warnings warn() has handed out since the process began:
// what a tool's summary counts and --strict refuses (cli::Tool).
std::size_t warning_count();

}  // namespace auvsurvey
