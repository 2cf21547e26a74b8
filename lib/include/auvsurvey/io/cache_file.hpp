#pragma once
// The one framing of the toolkit's cache files (auvsurvey-formats(5),
// "Cache files"): the gain cache (metrics/gain_cache.hpp, a text body) and
// the score cache (survey/scoring.hpp, a binary body) alike.
//
//   # auvsurvey NAME cache VERSION\n      the first line
//   BODY                                  the cache's own, text or binary
//   checksum HHHHHHHHHHHHHHHH\n           the last 26 bytes
//
// HHHHHHHHHHHHHHHH is the 64-bit FNV-1a (core/hash.hpp) of every byte
// before the checksum line, in 16 lower-case hexadecimal digits. A cache is
// only ever a cache: a file of another version of it (older or newer) is a
// miss, recomputed and written anew, never an error; a file that is not one,
// or is truncated or damaged, is an Error naming it, and is never believed
// in part.

#include <optional>
#include <string>

namespace auvsurvey::io {

// The first line of cache NAME at VERSION, without its newline:
// "# auvsurvey NAME cache VERSION".
std::string cache_first_line(const std::string& name, int version);

// The framed file: first line, body, checksum line.
std::string frame_cache(const std::string& name, int version, const std::string& body);

// The body of a framed cache NAME at VERSION, from the whole file's bytes.
// nullopt where the file is this cache at another version, or starts with
// `older_first_line` (an earlier format of it that had no such framing, as
// the score cache's first binary files: "auvsurvey-score-cache 2"). Throws
// Error(path, line, ...) where it is anything else: not this cache, no
// checksum line at its end (truncated), or a checksum that does not match
// (damaged). `path` may be empty (the bytes came from elsewhere).
std::optional<std::string> cache_body(const std::string& bytes, const std::string& name, int version,
                                      const std::string& path, const std::string& older_first_line = {});

}  // namespace auvsurvey::io
