#include "auvsurvey/core/provenance.hpp"

#include <mutex>

#include "auvsurvey/version.hpp"

namespace auvsurvey {
namespace {

std::mutex& lock() {
  static std::mutex m;
  return m;
}
std::string& command_line() {
  static std::string c;
  return c;
}

}  // namespace

std::string shell_quote(const std::string& word) {
  if (!word.empty() && word.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789"
                                              "@%_+=:,./-") == std::string::npos)
    return word;
  std::string quoted = "'";
  for (const char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

void set_command_line(const std::string& tool, int argc, const char* const* argv) {
  std::string command = tool;
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "--") {  // operands only from here on
      for (; i < argc; ++i) command += " " + shell_quote(argv[i]);
      break;
    }
    if (word == "-q" || word == "--quiet" || word.rfind("--threads=", 0) == 0 || word.rfind("--output=", 0) == 0 ||
        word.rfind("--tile-row=", 0) == 0 || word.rfind("--maps-cache=", 0) == 0 || word.rfind("--hold-z=", 0) == 0 ||
        (word.size() > 2 && (word.rfind("-j", 0) == 0 || word.rfind("-o", 0) == 0)))
      continue;
    if (word == "-j" || word == "--threads" || word == "-o" || word == "--output" || word == "--tile-row" ||
        word == "--maps-cache" || word == "--hold-z") {
      ++i;  // and its value
      continue;
    }
    command += " " + shell_quote(word);
  }
  const std::lock_guard<std::mutex> guard(lock());
  command_line() = command;
}

Provenance provenance() {
  const std::lock_guard<std::mutex> guard(lock());
  return Provenance{kVersion, command_line()};
}

}  // namespace auvsurvey
