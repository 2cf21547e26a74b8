// Start-up time of command lines, side by side: each round runs every command
// once, in turn, so a busy machine slows them alike. Prints min, median and
// max wall time of each and the ratio of its median to the first command's
// (the baseline, e.g. OctoMap's convert_octree).
//
// usage: bench_startup ROUNDS 'baseline command' 'command' ...
// Words are split on spaces; stdout and stderr go to /dev/null. A command
// that exits non-zero is reported and stops the run.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

extern char** environ;

namespace {

std::vector<std::string> words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> w;
  for (std::string s; in >> s;) w.push_back(s);
  return w;
}

// Seconds from spawn to exit; -1 when the command fails.
double run_once(const std::vector<std::string>& argv_words) {
  std::vector<char*> argv;
  for (const auto& w : argv_words) argv.push_back(const_cast<char*>(w.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  const auto start = std::chrono::steady_clock::now();
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1.0;
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1.0;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? seconds : -1.0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: bench_startup ROUNDS 'baseline command' 'command' ...\n");
    return 2;
  }
  const int rounds = std::atoi(argv[1]);
  if (rounds < 1) {
    std::fprintf(stderr, "bench_startup: ROUNDS must be a positive number\n");
    return 2;
  }
  std::vector<std::vector<std::string>> commands;
  for (int i = 2; i < argc; ++i) commands.push_back(words(argv[i]));
  std::vector<std::vector<double>> times(commands.size());
  for (auto& c : commands)
    if (run_once(c) < 0.0) {  // also warms the page cache
      std::fprintf(stderr, "bench_startup: '%s' failed\n", c.front().c_str());
      return 1;
    }
  for (int r = 0; r < rounds; ++r)
    for (std::size_t k = 0; k < commands.size(); ++k) {
      const double t = run_once(commands[k]);
      if (t < 0.0) {
        std::fprintf(stderr, "bench_startup: '%s' failed\n", commands[k].front().c_str());
        return 1;
      }
      times[k].push_back(t);
    }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  const double base = median(times[0]);
  std::printf("%-40s %9s %9s %9s %7s\n", "command", "min_ms", "median_ms", "max_ms", "ratio");
  for (std::size_t k = 0; k < commands.size(); ++k) {
    const auto [lo, hi] = std::minmax_element(times[k].begin(), times[k].end());
    std::printf("%-40s %9.2f %9.2f %9.2f %7.2f\n", argv[k + 2], *lo * 1e3, median(times[k]) * 1e3, *hi * 1e3,
                median(times[k]) / base);
  }
  return 0;
}
