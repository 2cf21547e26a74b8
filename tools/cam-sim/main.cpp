// cam-sim: render rectified stereo pairs (or fast depth clouds) of a terrain.
#include <auvsurvey/core/format.hpp>
#include <auvsurvey/cli/tool.hpp>
#include <auvsurvey/io/csv.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/io/poses.hpp>
#include <auvsurvey/sim/camera_sim.hpp>

#include <chrono>
#include <filesystem>
#include <cmath>

using namespace auvsurvey;

int main(int argc, char** argv) {
  cli::Tool tool("cam-sim", "Render rectified stereo pairs of a textured terrain, or fast depth clouds (.pcd).");
  CLI::App& app = tool.app();

  std::string terrain_path, poses_path, path_path, output;
  double altitude = defaults::kCameraAltitudeM, voxel = 0.0, exposure_range = 0.0;
  cli::CameraArgs camera;
  bool fast = false;
  sim::CameraSimOptions options;
  sim::FastCloudOptions fast_options;
  std::string encoding = "binary";
  std::size_t first_view = 0;
  app.add_option("terrain", terrain_path, "Terrain: STEM or any of STEM.ply, STEM.tif, STEM.png")->required();
  auto* poses_opt = app.add_option("--poses", poses_path, "Pose table of the left camera (auvsurvey-formats(5))");
  auto* path_opt = app.add_option("--path", path_path, "Path table (x_m, y_m, z_m; yaw_rad or along the path): a downward camera at --altitude");
  poses_opt->excludes(path_opt);
  app.add_option("-o,--output", output, "Folder to write; with --fast, a .pcd file (one view, '-' stdout) or a folder");
  app.add_option("--altitude", altitude, "Height above the seafloor under each waypoint, metres")
      ->check(cli::positive_at_most(1000.0))->capture_default_str();
  cli::add_camera_options(app, camera, true);
  app.add_option("--attenuation", options.attenuation, "Water-column attenuation coefficient, 1/m")
      ->check(cli::in_range(0.0, 100.0))->capture_default_str();
  app.add_option("--backscatter", options.backscatter, "Backscatter at infinite range, fraction of full scale")
      ->check(cli::in_range(0.0, 1.0))->capture_default_str();
  app.add_option("--noise", options.noise_sigma, "Sensor noise standard deviation, grey levels")
      ->check(cli::in_range(0.0, 255.0))->capture_default_str();
  app.add_option("--exposure-range", exposure_range, "Range at which white reads 80 % (default: --altitude)");
  app.add_option("--seed", options.seed, "Seed of the sensor noise")->capture_default_str();
  app.add_option("--first-view", first_view,
                 "Number of the first view (file names and noise streams), to continue a sequence")
      ->check(cli::non_negative())->capture_default_str();
  app.add_flag("--fast", fast, "Write depth clouds (ray-cast depth + stereo error model) instead of images");
  app.add_option("--pixel-step", fast_options.pixel_step, "Fast mode: every n-th pixel in each direction")
      ->check(CLI::Range(1, 1024))->capture_default_str();
  app.add_option("--disparity-sigma", fast_options.disparity_sigma, "Fast mode: disparity noise, pixels")
      ->check(cli::non_negative())->capture_default_str();
  app.add_option("--min-range", fast_options.min_range, "Fast mode: nearest point kept, metres")->capture_default_str();
  app.add_option("--max-range", fast_options.max_range, "Fast mode: farthest point kept, metres (0: no limit)")
      ->capture_default_str();
  app.add_option("--voxel", voxel, "Fast mode: VoxelGrid leaf in metres (0: keep every point)")->capture_default_str();
  app.add_option("--encoding", encoding, "Fast mode: PCD encoding")
      ->check(CLI::IsMember({"ascii", "binary", "binary_compressed"}))->capture_default_str();

  std::vector<std::string> score_clouds;
  app.add_option("--score", score_clouds,
                 "Instead of rendering: distance of each cloud's points to the terrain mesh, as CSV on stdout");

  tool.add_threads_option();

  return tool.run(argc, argv, [&] {
    if (!score_clouds.empty()) {
      const terrain::Terrain terrain = terrain::load_terrain(terrain_path);
      const sim::Raycaster raycaster(terrain.mesh);
      io::CsvWriter csv(std::cout, {"cloud", "points", "measured", "mean_m", "p95_m", "max_m"});
      for (const auto& c : score_clouds) {
        const auto d = sim::cloud_to_mesh_distance(raycaster, io::read_pcd(c));
        csv << c << d.points << d.measured << d.mean << d.p95 << d.max;
        csv.end_row();
      }
      return;
    }
    if (output.empty()) throw UsageError("--output is required");
    if (poses_path.empty() == path_path.empty()) throw UsageError("give --poses or --path");
    // A folder's poses.csv and calibration.yml are outputs too.
    for (const auto& in : {poses_path, path_path, terrain_path})
      for (const char* name : {"", "poses.csv", "calibration.yml"})
        if (!in.empty()) io::refuse_output_over_input((std::filesystem::path(output) / name).string(), in);
    if (!fast && (app.count("--pixel-step") || app.count("--disparity-sigma") || app.count("--voxel")))
      throw UsageError("--pixel-step, --disparity-sigma and --voxel apply to --fast");
    options.camera = camera.model();
    options.exposure_range = exposure_range > 0.0 ? exposure_range : altitude;

    const terrain::Terrain terrain = terrain::load_terrain(terrain_path);
    std::vector<Pose> poses;
    if (!poses_path.empty()) poses = io::read_poses(io::CsvTable::read(poses_path));
    else poses = sim::camera_poses_from_path(terrain, io::CsvTable::read(path_path), altitude);
    if (poses.empty()) throw Error(poses_path.empty() ? path_path : poses_path, "no poses");
    const sim::CameraSimulator simulator(terrain, options);
    const auto start = std::chrono::steady_clock::now();
    const sim::ViewsReport report =
        fast ? sim::write_fast_views(simulator, poses, fast_options, voxel, output, io::parse_pcd_encoding(encoding),
                                     tool.progress(), first_view)
             : sim::write_rendered_views(simulator, poses, output, tool.progress(), first_view);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    tool.note(std::to_string(report.views) + " views, " +
              (fast ? std::to_string(report.points) + " points" : std::to_string(report.views) + " pairs") + "; " +
              std::to_string(report.rays) + " rays in " + human_number(std::round(seconds * 100) / 100) + " s (" +
              human_number(std::round(report.rays / std::max(seconds, 1e-9) / 1e4) / 100) + " Mrays/s)");
  });
}
