#pragma once
// What made an output: the toolkit's version and the command line of the
// run. cli::Tool records the command line once, after parsing, for writers
// of formats with room for it (GeoTIFF metadata, auvsurvey-formats(5)); a
// program that uses the library without cli::Tool records none, and its
// outputs carry the version alone.

#include <string>

namespace auvsurvey {

struct Provenance {
  std::string version;  // "0.1.0"
  std::string command;  // "oct-rugosity map.ot -o rugosity.tif"; empty when none was recorded
};

// Records `tool` and argv[1..argc-1], each word quoted for a POSIX shell
// where it needs it, so that the command can be pasted back into one. Left
// out are where the run wrote (-o/--output FILE), the options that by
// design change no output (-q/--quiet, -j/--threads N, --maps-cache DIR:
// plan-path's cache of work already done), the one that picks which of a
// run's outputs a job writes (--tile-row J: a map set's row of tiles) and
// the one that hands a job what the run would compute itself (--hold-z Z:
// oct-infogain's height for cells with no surface, as --print-hold-z printed
// it; a job given another height is not told apart): the
// record is how the content was made, so the same content is the same bytes
// whatever the thread count, the cache, the output's name, or the number of
// outputs one run (or job) wrote.
// Command lines are recorded as given: one that names a secret leaks it.
void set_command_line(const std::string& tool, int argc, const char* const* argv);
Provenance provenance();

// `word` as a POSIX shell reads it back: unchanged when it holds only
// characters no shell treats specially, else in single quotes.
std::string shell_quote(const std::string& word);

}  // namespace auvsurvey
