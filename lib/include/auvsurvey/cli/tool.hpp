#pragma once
// What every tool shares, so that a tool's main.cpp is short glue:
//   - CLI11 parsing; --help and --version print to stdout and exit 0;
//   - exit codes: 0 success, 1 bad data or runtime failure, 2 usage error;
//   - one-line errors "tool: file[:line]: message" on stderr;
//   - -q/--quiet, and a progress bar on stderr only when it is a terminal;
//   - warnings (core/warning.hpp) as "tool: warning: ..." on stderr, each
//     once, counted in a closing note; --strict makes any of them exit 1
//     with no output written.

#include <CLI/CLI.hpp>

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "auvsurvey/core/defaults.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/sensors/camera.hpp"

namespace auvsurvey::cli {

enum ExitCode : int { kSuccess = 0, kDataError = 1, kUsageError = 2 };

class Tool {
 public:
  Tool(std::string name, std::string description);

  CLI::App& app() { return app_; }
  const std::string& name() const { return name_; }
  bool quiet() const { return quiet_; }

  // Draws a progress bar on stderr when it is a terminal and -q was not given;
  // with --progress (add_progress_option) also when it is not, as a line at
  // each tenth and each new stage; otherwise a callback that does nothing.
  ProgressFn progress() const;
  // Adds --progress: progress lines on stderr even when it is no terminal
  // (a log file, a batch job); -q wins.
  void add_progress_option();
  // A line "tool: message" on stderr, unless -q.
  void note(const std::string& message) const;

  // Adds -j/--threads for a tool whose library calls run on the shared pool
  // (core/parallel.hpp): run() makes it the pool's default before the body.
  void add_threads_option();
  // The threads a run uses: -j, else the pool's default (the machine's cores).
  unsigned threads() const;

  // The option a library quantity (core/quantity_error.hpp) is read from,
  // where it is not "--" and the quantity's words joined by '-' (the
  // default: "tile margin" -> --tile-margin, when the tool has that option).
  void name_quantity(const std::string& quantity, const std::string& option);

  // Parses the arguments, runs `body`, and maps every failure to its exit code
  // and one-line message (a library quantity named by its option). Returns
  // the exit code for main() to return.
  int run(int argc, char** argv, const std::function<void()>& body);

 private:
  std::string name_;
  CLI::App app_;
  bool quiet_ = false;
  bool progress_ = false;  // --progress
  bool strict_ = false;   // --strict: a warning fails the run (core/warning.hpp)
  unsigned threads_ = 0;  // 0: -j not given
  std::map<std::string, std::string> quantity_options_;  // name_quantity
};

// Adds --p-hit, --p-miss, --max-range, --clamp-min, --clamp-max, with the
// defaults already in `model` shown in --help.
void add_sensor_model_options(CLI::App& app, map::SensorModel& model);

// Parses "x,y,z" style options: `values` must hold exactly `n` numbers.
CLI::Option* add_vector_option(CLI::App& app, const std::string& name, std::vector<double>& values,
                               std::size_t n, const std::string& description);

// CLI11 checks that run while the arguments are parsed, so that a value out
// of its domain is a usage error (exit 2) before any input is read, whatever
// the input holds. Unlike CLI::Range and CLI::PositiveNumber they refuse NaN,
// and they work on integer options too (the text is checked as a number
// before CLI11 converts it, so "-1" is refused before an unsigned option
// would wrap it round).
CLI::Validator in_range(double min, double max);        // min <= value <= max
CLI::Validator in_open_range(double min, double max);   // min < value < max
CLI::Validator in_range_below(double min, double max);  // min <= value < max
CLI::Validator positive_at_most(double max);            // 0 < value <= max
CLI::Validator positive();                              // value > 0
CLI::Validator non_negative();                          // value >= 0

// The rugosity window sizes of a --windows option ("0.5,1,2"): 1 to 32
// positive lengths up to 1e6 m. Throws UsageError naming the bad item.
std::vector<double> parse_window_sizes(const std::string& text);

// Options several tools share, declared once here so that each has one name,
// one unit and one default (core/defaults.hpp) in every tool; auvsurvey(7)
// lists them. `what` begins the description ("Proposed: ", "Camera pass: ").

// --width, --height, --hfov (degrees, [kHfovMinDeg, kHfovMaxDeg]) and, with
// `baseline`, --baseline of a stereo camera.
struct CameraArgs {
  int width = defaults::kImageWidthPx;
  int height = defaults::kImageHeightPx;
  double hfov_deg = defaults::kHfovDeg;
  double baseline = defaults::kBaselineM;
  sensors::CameraModel model() const;
};
void add_camera_options(CLI::App& app, CameraArgs& camera, bool baseline, const std::string& what = "",
                        const std::string& group = "");

// --start X,Y[,HEADING_DEG]: a position and an optional heading in degrees
// counter-clockwise from +x (default kStartHeadingDeg).
CLI::Option* add_start_option(CLI::App& app, std::vector<double>& start, const std::string& what);
// The heading --start gave, or the default, in radians. Throws UsageError
// for a non-finite value.
double start_heading_rad(const std::vector<double>& start);

// -w,--rugosity-window: the fast rugosity's support window, metres.
CLI::Option* add_rugosity_window_option(CLI::App& app, double& window_m, const std::string& what = "",
                                        const std::string& group = "");
// --top: the top surface of a fast rugosity, subvoxel (default) or voxel.
CLI::Option* add_top_option(CLI::App& app, std::string& top, const std::string& what = "",
                            const std::string& group = "");
// --recon: the score's reconstruction, heightfield (default) or poisson.
CLI::Option* add_recon_option(CLI::App& app, std::string& recon, const std::string& group = "");
// --score-top: the map's points the score's reconstruction takes, subvoxel
// (default) or voxel.
CLI::Option* add_score_top_option(CLI::App& app, std::string& top, const std::string& group = "");
// --ping-rate: multibeam pings per second.
CLI::Option* add_ping_rate_option(CLI::App& app, double& hz, const std::string& group = "");
// --loops: whether a proposed or fb step whose planned path would loop over
// its own or the recent track takes another approach, goal or straight on
// (avoid, the default) or not (allow, the paper's planner).
CLI::Option* add_loops_option(CLI::App& app, std::string& loops, const std::string& group = "");

// --tile-edge and --margin of a new map set (auvsurvey-formats(5), "Map sets"),
// as the tools that write one take them.
struct MapSetArgs {
  double tile_edge = 0.0, margin = 5.0;
  CLI::Option* tile_edge_option = nullptr;
  CLI::Option* margin_option = nullptr;
  bool given() const { return tile_edge_option->count() + margin_option->count() > 0; }
  // The tile edge given, else the set's default for the resolution.
  double edge(double resolution) const;
  // The margin given, else the default at most the tile edge.
  double margin_for(double edge) const;
};
void add_map_set_options(CLI::App& app, MapSetArgs& args);

// --tile-row J: one job's row of a map set's tiles (tile_I_J), for GNU
// parallel or a Slurm array; all rows' jobs give the sequential run's bytes.
// A writing job (sonar2oct, oct-insert) writes the row's tiles; a computing
// one (oct-rugosity, oct-infogain) the row's cells, which needs --area.
struct TileRowArg {
  int row = 0;
  CLI::Option* option = nullptr;
  std::optional<int> value() const { return option->count() ? std::optional<int>(row) : std::nullopt; }
};
enum class TileRowJob { write, compute };
void add_tile_row_option(CLI::App& app, TileRowArg& arg, TileRowJob job);

// An old name of `option`, kept so that scripts still run: it takes the same
// value, is left out of --help, and warns that `option`'s name replaces it.
// Giving both is a usage error.
void add_deprecated_alias(CLI::App& app, CLI::Option* option, const std::string& old_name);

}  // namespace auvsurvey::cli
