#include "auvsurvey/cli/tool.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <clocale>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <limits>
#include <new>
#include <sstream>
#include <stdexcept>

#include "auvsurvey/core/quantity_error.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/core/parallel.hpp"
#include "auvsurvey/core/provenance.hpp"
#include "auvsurvey/core/warning.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/map/map_set.hpp"
#include "auvsurvey/version.hpp"

namespace auvsurvey::cli {
namespace {

// One line redrawn in place: "tool: stage [#######.......]  50% (5/10)".
class TerminalProgress {
 public:
  explicit TerminalProgress(std::string tool) : tool_(std::move(tool)) {}
  void operator()(const std::string& stage, std::size_t done, std::size_t total) {
    const int percent = total == 0 ? 100 : static_cast<int>(100.0 * static_cast<double>(done) / total);
    if (stage == stage_ && percent == percent_) return;
    if (stage != stage_ && !stage_.empty() && percent_ < 100) std::cerr << '\n';
    stage_ = stage;
    percent_ = percent;
    const int width = 30, filled = percent * width / 100;
    std::cerr << '\r' << tool_ << ": " << stage << " [" << std::string(filled, '#')
              << std::string(width - filled, '.') << "] " << percent << "% (" << done << '/' << total << ")";
    if (done >= total) std::cerr << '\n';
    std::cerr.flush();
  }

 private:
  std::string tool_;
  std::string stage_;
  int percent_ = -1;
};

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// "; did you mean --output?" for an unknown option close to a known one.
std::string nearest_option(const CLI::App& app, const std::vector<std::string>& unknown) {
  for (std::string arg : unknown) {
    if (arg.size() < 2 || arg[0] != '-') continue;
    arg = arg.substr(0, arg.find('='));
    std::string best;
    std::size_t best_distance = std::string::npos;
    for (const CLI::Option* opt : app.get_options()) {
      for (const auto& n : opt->get_lnames()) {
        const std::string name = "--" + n;
        const std::size_t d = edit_distance(arg, name);
        if (d < best_distance) best_distance = d, best = name;
      }
    }
    if (!best.empty() && best_distance <= std::max<std::size_t>(2, arg.size() / 3))
      return "; did you mean " + best + "?";
  }
  return {};
}

}  // namespace

Tool::Tool(std::string name, std::string description) : name_(std::move(name)), app_(std::move(description), name_) {
  // Numbers are read and written with '.' whatever the user's locale.
  std::setlocale(LC_ALL, "C");
  std::locale::global(std::locale::classic());
  app_.set_version_flag("--version", std::string(name_) + " (auvsurvey) " + kVersion, "Print the version and exit");
  app_.add_flag("-q,--quiet", quiet_, "No progress bar and no notes on stderr (errors are still printed)");
  app_.add_flag("--strict", strict_,
                "Any warning (an input changed on the way: a tag ignored, a record skipped) fails the run: exit 1, "
                "no output written");
  app_.get_formatter()->column_width(32);
  // Warnings are printed even with -q: they say an output may not be what the
  // user expects (e.g. a map that lost its georeferencing).
  set_warning_handler(
      [tool = name_](const std::string& message) { std::cerr << tool << ": warning: " << printable(message) << '\n'; });
}

namespace {
// "tool: stage: 40% (40/100)" as lines, for a stderr that is no terminal: one
// at each new stage and each tenth, so a log file gets a dozen lines a stage.
class LineProgress {
 public:
  explicit LineProgress(std::string tool) : tool_(std::move(tool)) {}
  void operator()(const std::string& stage, std::size_t done, std::size_t total) {
    const int tenth = total == 0 ? 10 : static_cast<int>(10.0 * static_cast<double>(std::min(done, total)) / total);
    if (stage == stage_ && tenth == tenth_) return;
    stage_ = stage;
    tenth_ = tenth;
    std::cerr << tool_ << ": " << printable(stage) << ": " << tenth * 10 << "% (" << done << '/' << total << ")\n";
  }

 private:
  std::string tool_;
  std::string stage_;
  int tenth_ = -1;
};
}  // namespace

void Tool::add_progress_option() {
  app_.add_flag("--progress", progress_,
                "Progress on stderr even when it is no terminal: a line a stage and a tenth (-q wins)");
}

ProgressFn Tool::progress() const {
  if (quiet_) return {};
  if (!::isatty(STDERR_FILENO)) {
    if (!progress_) return {};
    auto lines = std::make_shared<LineProgress>(name_);
    return [lines](const std::string& stage, std::size_t done, std::size_t total) { (*lines)(stage, done, total); };
  }
  auto bar = std::make_shared<TerminalProgress>(name_);
  return [bar](const std::string& stage, std::size_t done, std::size_t total) { (*bar)(stage, done, total); };
}

void Tool::note(const std::string& message) const {
  if (!quiet_) std::cerr << name_ << ": " << printable(message) << '\n';
}

void Tool::add_threads_option() {
  app_.add_option("-j,--threads", threads_,
                  "Worker threads (default: the CPUs this process may use, as taskset or a Slurm task's CPU count "
                  "sets them, at most 16); the output does not depend on them")
      ->check(CLI::Range(1u, 256u));
}

unsigned Tool::threads() const { return threads_ ? threads_ : default_threads(); }

namespace {
// The option's value as a number, or NaN where it is none.
double number_of(const std::string& text) {
  double value = std::numeric_limits<double>::quiet_NaN();
  if (!CLI::detail::lexical_cast(text, value)) return std::numeric_limits<double>::quiet_NaN();
  return value;
}

// Every FLOAT option, whatever its own check, takes finite numbers only: NaN
// and infinities (1e400 reads as one) mean nothing for any of them, and a
// check of the value's domain that runs only once the input is read would
// let a bad input's error hide the bad option. Returns the error, or "".
std::string non_finite_option(const CLI::App& app) {
  for (const CLI::Option* option : app.get_options()) {
    if (option->count() == 0 || option->get_type_name().rfind("FLOAT", 0) != 0) continue;
    for (const std::string& result : option->results()) {
      std::stringstream items(result);
      std::string item;
      while (std::getline(items, item, ','))
        if (!std::isfinite(number_of(item)))
          return (option->get_lnames().empty() ? option->get_name() : "--" + option->get_lnames().front()) +
                 ": value " + item + " is not a finite number";
    }
  }
  return {};
}
}  // namespace

void Tool::name_quantity(const std::string& quantity, const std::string& option) {
  quantity_options_[quantity] = option;
}

int Tool::run(int argc, char** argv, const std::function<void()>& body) {
  try {
    app_.parse(argc, argv);
    const std::string non_finite = non_finite_option(app_);
    if (!non_finite.empty()) {
      std::cerr << name_ << ": " << printable(non_finite) << " (see " << name_ << " --help)\n";
      return kUsageError;
    }
  } catch (const CLI::CallForHelp& e) {
    return app_.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app_.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app_.exit(e);
  } catch (const CLI::ParseError& e) {
    const std::string hint = dynamic_cast<const CLI::ExtrasError*>(&e) ? nearest_option(app_, app_.remaining()) : "";
    std::cerr << name_ << ": " << printable(e.what() + hint) << " (see " << name_ << " --help)\n";
    return kUsageError;
  }
  if (threads_) set_default_threads(threads_);
  // Outputs with room for it record what made them (core/provenance.hpp).
  set_command_line(name_, argc, argv);
  try {
    // All of a run's files appear together or not at all, and only once
    // whatever went to stdout reached it.
    io::CommitGroup outputs;
    body();
    errno = 0;
    std::cout.flush();
    if (std::fflush(stdout) != 0 || std::ferror(stdout) || !std::cout)
      throw Error("<stdout>", std::string("write failed: ") + std::strerror(errno ? errno : EIO));
    // The summary of the warnings printed above (each once), or with
    // --strict the run's failure: its outputs are left unwritten.
    const std::size_t warnings = warning_count();
    const std::string counted = std::to_string(warnings) + (warnings == 1 ? " warning" : " warnings");
    if (warnings > 0 && strict_) {
      std::cerr << name_ << ": --strict: " << counted << "; no output written\n";
      return kDataError;
    }
    outputs.commit();
    if (warnings > 0) note(counted + " (above)");
    return kSuccess;
  } catch (const QuantityError& e) {
    // The library names the quantity; the user gave it as an option.
    std::string option;
    if (const auto named = quantity_options_.find(e.quantity()); named != quantity_options_.end()) {
      option = named->second;
    } else {
      option = "--" + e.quantity();
      std::replace(option.begin(), option.end(), ' ', '-');
      if (!app_.get_option_no_throw(option)) option = e.quantity();
    }
    std::cerr << name_ << ": " << printable(option + e.rest()) << '\n';
    return kUsageError;
  } catch (const UsageError& e) {
    std::cerr << name_ << ": " << printable(e.what()) << '\n';
    return kUsageError;
  } catch (const Error& e) {
    std::cerr << name_ << ": " << printable(e.what()) << '\n';
  } catch (const std::bad_alloc&) {
    std::cerr << name_ << ": out of memory\n";
  } catch (const std::length_error&) {
    // "vector::reserve", "cannot create std::vector larger than max_size()":
    // a count or extent read from an input that no memory could hold.
    std::cerr << name_ << ": out of memory: the input asks for more than can be held (a count or extent too large)\n";
  } catch (const std::filesystem::filesystem_error& e) {
    // "filesystem error: cannot create directories: Not a directory [a/b]"
    // in the tool's words: the path, then what is wrong.
    const std::string path = e.path1().empty() ? std::string() : e.path1().string() + ": ";
    std::cerr << name_ << ": " << printable(path + e.code().message()) << '\n';
  } catch (const std::exception& e) {
    std::cerr << name_ << ": internal error: " << printable(e.what()) << '\n';
  }
  return kDataError;
}

void add_sensor_model_options(CLI::App& app, map::SensorModel& model) {
  app.add_option("--p-hit", model.p_hit, "Probability that a voxel holding a return is occupied")
      ->capture_default_str()->group("Sensor model");
  app.add_option("--p-miss", model.p_miss, "Probability that a voxel a ray passes through is occupied")
      ->capture_default_str()->group("Sensor model");
  app.add_option("--max-range", model.max_range, "Longest ray in metres; returns beyond it update free space only (<= 0: no limit)")
      ->capture_default_str()->group("Sensor model");
  app.add_option("--clamp-min", model.clamp_min, "Lowest probability a voxel can reach")
      ->capture_default_str()->group("Sensor model");
  app.add_option("--clamp-max", model.clamp_max, "Highest probability a voxel can reach")
      ->capture_default_str()->group("Sensor model");
}

namespace {
constexpr bool kOpen = true, kClosed = false;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

// The check that a value lies in an interval, written as one in --help and
// in the error: "(0, 1]", "[0, inf)". An open end excludes its bound. NaN
// lies in none.
CLI::Validator interval(double min, bool min_open, double max, bool max_open) {
  const std::string domain = std::string("in ") + (min_open ? "(" : "[") + human_number(min) + ", " +
                             human_number(max) + (max_open ? ")" : "]");
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const double v = number_of(text);
        const bool above = min_open ? v > min : v >= min;
        const bool below = max_open ? v < max : v <= max;
        return above && below ? std::string() : "value " + text + " is not a number " + domain;
      },
      "NUMBER " + domain);
}
}  // namespace

CLI::Validator in_range(double min, double max) { return interval(min, kClosed, max, kClosed); }
CLI::Validator in_open_range(double min, double max) { return interval(min, kOpen, max, kOpen); }
CLI::Validator in_range_below(double min, double max) { return interval(min, kClosed, max, kOpen); }
CLI::Validator positive_at_most(double max) { return interval(0.0, kOpen, max, kClosed); }
CLI::Validator positive() { return interval(0.0, kOpen, kInfinity, kOpen); }
CLI::Validator non_negative() { return interval(0.0, kClosed, kInfinity, kOpen); }

std::vector<double> parse_window_sizes(const std::string& text) {
  std::vector<double> sizes;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    const auto value = io::parse_double(item);
    if (!value || !(*value > 0.0) || *value > 1e6) throw UsageError("--windows: '" + item + "' is not a positive length");
    sizes.push_back(*value);
  }
  if (sizes.empty() || sizes.size() > 32) throw UsageError("--windows takes 1 to 32 sizes, comma-separated");
  return sizes;
}

CLI::Option* add_vector_option(CLI::App& app, const std::string& name, std::vector<double>& values, std::size_t n,
                               const std::string& description) {
  return app.add_option(name, values, description)
      ->delimiter(',')
      ->expected(static_cast<int>(n))
      // Without this CLI11 keeps taking arguments (a following positional) until
      // it has n of them, though one "x,y,z" already holds all n values.
      ->allow_extra_args(false)
      ->check(CLI::Validator(
          [](std::string& s) {
            double v = 0;
            try {
              std::size_t used = 0;
              v = std::stod(s, &used);
              if (used != s.size()) return std::string("'" + s + "' is not a number");
            } catch (...) {
              return std::string("'" + s + "' is not a number");
            }
            return std::isfinite(v) ? std::string() : std::string("'" + s + "' is not finite");
          },
          "NUMBER"));
}

sensors::CameraModel CameraArgs::model() const {
  return sensors::CameraModel::from_fov(width, height, hfov_deg * M_PI / 180.0, baseline);
}

namespace {
CLI::Option* in_group(CLI::Option* option, const std::string& group) {
  return group.empty() ? option : option->group(group);
}
// "Proposed, the gain's " + "camera ..." or, with no prefix, "Camera ...".
std::string sentence(const std::string& what, const std::string& rest) {
  std::string text = what + rest;
  if (what.empty() && !text.empty()) text[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(text[0])));
  return text;
}
std::string number_text(double value) { return io::format_double(value); }
}  // namespace

void add_camera_options(CLI::App& app, CameraArgs& camera, bool baseline, const std::string& what,
                        const std::string& group) {
  in_group(app.add_option("--width", camera.width, sentence(what, "camera image width, pixels"))
               ->check(CLI::Range(16, 16384))->capture_default_str(), group);
  in_group(app.add_option("--height", camera.height, sentence(what, "camera image height, pixels"))
               ->check(CLI::Range(16, 16384))->capture_default_str(), group);
  in_group(app.add_option("--hfov", camera.hfov_deg, sentence(what, "camera horizontal field of view, degrees"))
               ->check(in_range(defaults::kHfovMinDeg, defaults::kHfovMaxDeg))->capture_default_str(), group);
  if (baseline)
    in_group(app.add_option("--baseline", camera.baseline, sentence(what, "stereo baseline, metres"))
                 ->check(positive_at_most(10.0))->capture_default_str(), group);
}

CLI::Option* add_start_option(CLI::App& app, std::vector<double>& start, const std::string& what) {
  return app.add_option("--start", start,
                        what + " X,Y[,HEADING]: world metres, heading in degrees counter-clockwise from +x (default " +
                            number_text(defaults::kStartHeadingDeg) + ": north)")
      ->delimiter(',')
      ->expected(2, 3)
      ->allow_extra_args(false);
}

double start_heading_rad(const std::vector<double>& start) {
  for (double v : start)
    if (!std::isfinite(v)) throw UsageError("--start must be finite numbers");
  const double degrees = start.size() > 2 ? start[2] : defaults::kStartHeadingDeg;
  return degrees * M_PI / 180.0;
}

CLI::Option* add_rugosity_window_option(CLI::App& app, double& window_m, const std::string& what,
                                        const std::string& group) {
  window_m = defaults::kRugosityWindowM;
  return in_group(app.add_option("-w,--rugosity-window", window_m, sentence(what, "fast rugosity support window edge, metres"))
                      ->check(positive_at_most(1e4))->capture_default_str(), group);
}

CLI::Option* add_top_option(CLI::App& app, std::string& top, const std::string& what, const std::string& group) {
  top = defaults::kTopSurfaceName;
  return in_group(app.add_option("--top", top,
                                 sentence(what, "top surface of the fast rugosity: subvoxel (the mean height of the hits "
                                                "in the top voxel) or voxel (the voxel centre, the paper's)"))
                      ->check(CLI::IsMember({"subvoxel", "voxel"}))->capture_default_str(), group);
}

CLI::Option* add_recon_option(CLI::App& app, std::string& recon, const std::string& group) {
  recon = defaults::kReconstructionName;
  return in_group(app.add_option("--recon", recon, "Score's reconstruction: heightfield or poisson (the paper's)")
                      ->check(CLI::IsMember({"poisson", "heightfield"}))->capture_default_str(), group);
}

CLI::Option* add_score_top_option(CLI::App& app, std::string& top, const std::string& group) {
  top = defaults::kTopSurfaceName;
  return in_group(app.add_option("--score-top", top,
                                 "Map points the reconstruction takes: subvoxel (one per column, at its sub-voxel top "
                                 "height) or voxel (every occupied voxel's centre, the paper's)")
                      ->check(CLI::IsMember({"subvoxel", "voxel"}))->capture_default_str(), group);
}

CLI::Option* add_ping_rate_option(CLI::App& app, double& hz, const std::string& group) {
  return in_group(app.add_option("--ping-rate", hz, "Multibeam pings per second (a ping every speed / rate metres)")
                      ->check(positive())->capture_default_str(), group);
}

CLI::Option* add_loops_option(CLI::App& app, std::string& loops, const std::string& group) {
  return in_group(app.add_option("--loops", loops,
                                 "Proposed, fb: a step whose planned path would loop over its own or the recent track "
                                 "takes another approach, the next goal or straight on (avoid), or flies the "
                                 "first-ranked goal's shortest approach regardless (allow, the paper's)")
                      ->check(CLI::IsMember({"avoid", "allow"}))->capture_default_str(), group);
}

void add_map_set_options(CLI::App& app, MapSetArgs& args) {
  args.tile_edge_option =
      app.add_option("--tile-edge", args.tile_edge,
                     "Tile edge of a new map set, metres: the resolution times a power of two (default 256 voxels)")
          ->check(positive());
  args.margin_option = app.add_option("--margin", args.margin,
                                      "Margin of a new map set, metres: how far tile-local products may read into "
                                      "the neighbours (at most the tile edge)")
                           ->check(in_range(0.0, 1e5))
                           ->capture_default_str();
}

void add_tile_row_option(CLI::App& app, TileRowArg& arg, TileRowJob job) {
  arg.option =
      app.add_option("--tile-row", arg.row,
                     job == TileRowJob::write
                         ? "Into a map set: write only row J of its tiles (tile_I_J.ot), one job of many (GNU parallel, "
                           "a Slurm array); all rows' jobs write the sequential run's set"
                         : "Map set: compute only row J of its tiles, one job of many (GNU parallel, a Slurm array); "
                           "needs --area")
          ->check(CLI::Range(-1000000, 1000000));
}

double MapSetArgs::edge(double resolution) const {
  return tile_edge_option->count() ? tile_edge : map::MapSetIndex::default_tile_edge(resolution);
}

double MapSetArgs::margin_for(double edge) const { return margin_option->count() ? margin : std::min(margin, edge); }

void add_deprecated_alias(CLI::App& app, CLI::Option* option, const std::string& old_name) {
  const std::string name = "--" + option->get_lnames().front();
  CLI::Option* alias = app.add_option_function<std::string>(
      old_name,
      [option, old_name, name](const std::string& value) {
        if (option->count() > 0) throw CLI::ValidationError(old_name, "give " + name + " alone (" + old_name + " is its old name)");
        warn(old_name + " is an old name of " + name + " and will go: use " + name);
        option->add_result(value);
        option->run_callback();
      },
      "");
  alias->group("");  // not in --help: one name a quantity
}

}  // namespace auvsurvey::cli
