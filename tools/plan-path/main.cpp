// plan-path: coverage patterns (Zamboni racetrack, lawnmower) as path tables.
#include <auvsurvey/cli/tool.hpp>
#include <auvsurvey/io/csv.hpp>
#include <auvsurvey/planning/patterns.hpp>

using namespace auvsurvey;

int main(int argc, char** argv) {
  cli::Tool tool("plan-path", "Plan an AUV survey path over a rectangular area and write it as a path table (CSV).");
  CLI::App& app = tool.app();

  std::string pattern = "zamboni", output = "-", lanes_along = "auto";
  std::vector<double> area;
  planning::PatternOptions options;
  double altitude = 10.0, swath_deg = 60.0, overlap = 0.2;
  app.add_option("-p,--pattern,--method", pattern, "Path to plan")
      ->check(CLI::IsMember({"zamboni", "lawnmower"}))->capture_default_str();
  cli::add_vector_option(app, "--area", area, 4, "Survey area X_MIN,Y_MIN,X_MAX,Y_MAX in world metres")->required();
  app.add_option("-o,--output", output, "Path table to write ('-': stdout)")->capture_default_str();
  app.add_option("-s,--spacing", options.spacing,
                 "Largest distance between lanes in metres (default: the sonar swath at --altitude, less --overlap)");
  app.add_option("--altitude", altitude, "Sonar altitude above the seafloor in metres, for the default spacing and --z")
      ->capture_default_str();
  app.add_option("--swath", swath_deg, "Full sonar swath angle in degrees, for the default spacing")->capture_default_str();
  app.add_option("--overlap", overlap, "Fraction of a swath shared by neighbouring lanes, for the default spacing")
      ->capture_default_str();
  app.add_option("-R,--turn-radius", options.turn_radius, "Vehicle turning radius in metres")->capture_default_str();
  app.add_option("--z", options.z, "z of every waypoint in world metres (default: --altitude)");
  app.add_option("--step", options.step, "Largest distance between waypoints in metres")->capture_default_str();
  app.add_option("--lanes-along", lanes_along, "Lane direction: x, y, or auto (the area's longer side)")
      ->check(CLI::IsMember({"auto", "x", "y"}))->capture_default_str();

  return tool.run(argc, argv, [&] {
    options.area = {area[0], area[1], area[2], area[3]};
    if (!app.count("--spacing")) options.spacing = planning::swath_line_spacing(altitude, swath_deg, overlap);
    if (!app.count("--z")) options.z = altitude;
    options.axis = lanes_along == "x" ? planning::LaneAxis::x
                   : lanes_along == "y" ? planning::LaneAxis::y
                                        : planning::LaneAxis::automatic;
    const auto kind = pattern == "lawnmower" ? planning::Pattern::lawnmower : planning::Pattern::zamboni;
    const planning::PlannedPath planned = planning::plan_pattern(kind, options);
    planning::write_path_file(output, planned.path);
    tool.note(pattern + ": " + std::to_string(planned.lanes) + " lanes " + io::format_double(planned.lane_spacing) +
              " m apart, path length " + io::format_double(planned.length()) + " m, " +
              std::to_string(planned.path.size()) + " waypoints, " + std::to_string(planned.loop_turns) +
              " loop turns");
  });
}
