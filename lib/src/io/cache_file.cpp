#include "auvsurvey/io/cache_file.hpp"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/hash.hpp"

namespace auvsurvey::io {

namespace {

constexpr std::size_t kChecksumLine = 26;  // "checksum " + 16 digits + "\n"

long lines_in(const std::string& bytes) { return static_cast<long>(std::count(bytes.begin(), bytes.end(), '\n')); }

}  // namespace

std::string cache_first_line(const std::string& name, int version) {
  return "# auvsurvey " + name + " cache " + std::to_string(version);
}

std::string frame_cache(const std::string& name, int version, const std::string& body) {
  std::string out = cache_first_line(name, version) + "\n";
  out += body;
  char line[kChecksumLine + 1];
  std::snprintf(line, sizeof line, "checksum %016" PRIx64 "\n", fnv1a(out));
  return out + line;
}

std::optional<std::string> cache_body(const std::string& bytes, const std::string& name, int version,
                                      const std::string& path, const std::string& older_first_line) {
  if (!older_first_line.empty() && bytes.compare(0, older_first_line.size(), older_first_line) == 0) return std::nullopt;
  const std::string first = cache_first_line(name, version) + "\n";
  const std::string prefix = "# auvsurvey " + name + " cache ";
  if (bytes.compare(0, first.size(), first) != 0) {
    // Another version of this cache: digits to the end of the first line.
    if (bytes.compare(0, prefix.size(), prefix) == 0) {
      const std::size_t end = bytes.find('\n', prefix.size());
      const std::size_t digits = end == std::string::npos ? 0 : end - prefix.size();
      if (digits > 0 && digits <= 9 &&
          std::all_of(bytes.begin() + static_cast<long>(prefix.size()), bytes.begin() + static_cast<long>(end),
                      [](char c) { return c >= '0' && c <= '9'; }))
        return std::nullopt;
    }
    throw Error(path, 1, "not an auvsurvey " + name + " cache (its first line must be '" + first.substr(0, first.size() - 1) + "')");
  }
  const long lines = lines_in(bytes);
  const std::size_t tail = bytes.size() >= first.size() + kChecksumLine ? bytes.size() - kChecksumLine : std::string::npos;
  char hex[17] = {0};
  if (tail == std::string::npos || bytes.back() != '\n' || bytes.compare(tail, 9, "checksum ") != 0 ||
      std::sscanf(bytes.c_str() + tail, "checksum %16[0-9a-f]", hex) != 1 || std::string(hex).size() != 16)
    throw Error(path, lines, "truncated " + name + " cache: no 'checksum' line at its end");
  const std::uint64_t want = std::strtoull(hex, nullptr, 16);
  if (fnv1a(std::string_view(bytes).substr(0, tail)) != want)
    throw Error(path, lines, name + " cache damaged: its checksum does not match its content");
  return bytes.substr(first.size(), tail - first.size());
}

}  // namespace auvsurvey::io
