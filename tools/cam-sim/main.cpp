// cam-sim: render rectified stereo pairs (or fast depth clouds) of a terrain.
#include <auvsurvey/cli/tool.hpp>
#include <auvsurvey/io/csv.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/io/poses.hpp>
#include <auvsurvey/sensors/stereo.hpp>
#include <auvsurvey/sensors/stereo_calibration.hpp>
#include <auvsurvey/sim/camera_sim.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

using namespace auvsurvey;

namespace {
std::string numbered(const char* prefix, std::size_t i, const char* ext) {
  char name[64];
  std::snprintf(name, sizeof name, "%s-%04zu.%s", prefix, i, ext);
  return name;
}
}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool("cam-sim", "Render rectified stereo pairs of a textured terrain, or fast depth clouds (.pcd).");
  CLI::App& app = tool.app();

  std::string terrain_path, poses_path, path_path, output;
  double altitude = 3.0, hfov_deg = 60.0, voxel = 0.0, exposure_range = 0.0;
  int width = 1024, height = 768;
  bool fast = false;
  sim::CameraSimOptions options;
  sim::FastCloudOptions fast_options;
  std::string encoding = "binary";
  app.add_option("terrain", terrain_path, "Terrain: STEM or any of STEM.ply, STEM.tif, STEM.png")->required();
  auto* poses_opt = app.add_option("--poses", poses_path, "Pose table of the left camera (auvsurvey-formats(5))");
  auto* path_opt = app.add_option("--path", path_path, "Path table (x_m, y_m, yaw_rad): a downward camera at --altitude");
  poses_opt->excludes(path_opt);
  app.add_option("-o,--output", output, "Folder to write; with --fast, a .pcd file (one view, '-' stdout) or a folder");
  app.add_option("--altitude", altitude, "Height above the seafloor under each waypoint, metres")->capture_default_str();
  app.add_option("--width", width, "Image width, pixels")->capture_default_str();
  app.add_option("--height", height, "Image height, pixels")->capture_default_str();
  app.add_option("--hfov", hfov_deg, "Horizontal field of view, degrees")->capture_default_str();
  app.add_option("--baseline", options.camera.baseline, "Stereo baseline, metres")->capture_default_str();
  app.add_option("--attenuation", options.attenuation, "Water-column attenuation coefficient, 1/m")->capture_default_str();
  app.add_option("--backscatter", options.backscatter, "Backscatter at infinite range, fraction of full scale")
      ->capture_default_str();
  app.add_option("--noise", options.noise_sigma, "Sensor noise standard deviation, grey levels")->capture_default_str();
  app.add_option("--exposure-range", exposure_range, "Range at which white reads 80 % (default: --altitude)");
  app.add_option("--seed", options.seed, "Seed of the sensor noise")->capture_default_str();
  app.add_flag("--fast", fast, "Write depth clouds (ray-cast depth + stereo error model) instead of images");
  app.add_option("--pixel-step", fast_options.pixel_step, "Fast mode: every n-th pixel in each direction")
      ->capture_default_str();
  app.add_option("--disparity-sigma", fast_options.disparity_sigma, "Fast mode: disparity noise, pixels")
      ->capture_default_str();
  app.add_option("--min-range", fast_options.min_range, "Fast mode: nearest point kept, metres")->capture_default_str();
  app.add_option("--max-range", fast_options.max_range, "Fast mode: farthest point kept, metres (0: no limit)")
      ->capture_default_str();
  app.add_option("--voxel", voxel, "Fast mode: VoxelGrid leaf in metres (0: keep every point)")->capture_default_str();
  app.add_option("--encoding", encoding, "Fast mode: PCD encoding")
      ->check(CLI::IsMember({"ascii", "binary", "binary_compressed"}))->capture_default_str();

  std::vector<std::string> score_clouds;
  app.add_option("--score", score_clouds,
                 "Instead of rendering: distance of each cloud's points to the terrain mesh, as CSV on stdout");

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
    if (!(hfov_deg > 1.0 && hfov_deg < 179.0)) throw UsageError("--hfov must be between 1 and 179 degrees");
    if (width < 16 || height < 16 || width > 16384 || height > 16384)
      throw UsageError("--width and --height must be 16 to 16384");
    if (!fast && (app.count("--pixel-step") || app.count("--disparity-sigma") || app.count("--voxel")))
      throw UsageError("--pixel-step, --disparity-sigma and --voxel apply to --fast");
    const double baseline = options.camera.baseline;
    options.camera = sensors::CameraModel::from_fov(width, height, hfov_deg * M_PI / 180.0, baseline);
    options.exposure_range = exposure_range > 0.0 ? exposure_range : altitude;

    const terrain::Terrain terrain = terrain::load_terrain(terrain_path);
    std::vector<Pose> poses;
    if (!poses_path.empty()) poses = io::read_poses(io::CsvTable::read(poses_path));
    else poses = sim::camera_poses_from_path(terrain, io::CsvTable::read(path_path), altitude);
    if (poses.empty()) throw Error(poses_path.empty() ? path_path : poses_path, "no poses");
    const sim::CameraSimulator simulator(terrain, options);
    const auto start = std::chrono::steady_clock::now();
    std::size_t rays = 0, written = 0;

    if (fast) {
      const bool single = io::extension(output) == "pcd" || output == "-";
      if (single && poses.size() != 1)
        throw UsageError("a single .pcd output takes one pose; give a folder for " + std::to_string(poses.size()));
      if (!single) std::filesystem::create_directories(output);
      for (std::size_t i = 0; i < poses.size(); ++i) {
        report_progress(tool.progress(), "casting", i, poses.size());
        io::PointCloud cloud = simulator.fast_cloud(poses[i], i, fast_options);
        if (voxel > 0.0) cloud = sensors::voxel_downsample(cloud, voxel, terrain_path);
        written += cloud.points.size();
        rays += static_cast<std::size_t>((width + fast_options.pixel_step - 1) / fast_options.pixel_step) *
                ((height + fast_options.pixel_step - 1) / fast_options.pixel_step);
        io::write_pcd_file(single ? output : (std::filesystem::path(output) / numbered("view", i, "pcd")).string(),
                           cloud, io::parse_pcd_encoding(encoding));
      }
    } else {
      std::filesystem::create_directories(output);
      const std::filesystem::path folder(output);
      std::ostringstream table;
      std::vector<std::string> header = {"left_image", "right_image"};
      header.insert(header.end(), io::kPoseColumns.begin(), io::kPoseColumns.end());
      io::CsvWriter csv(table, header);
      for (std::size_t i = 0; i < poses.size(); ++i) {
        report_progress(tool.progress(), "rendering", i, poses.size());
        const sim::RenderedPair pair = simulator.render(poses[i], i);
        rays += pair.rays;
        const std::string left = numbered("left", i, "png"), right = numbered("right", i, "png");
        sensors::write_image((folder / left).string(), pair.left);
        sensors::write_image((folder / right).string(), pair.right);
        csv << left << right;
        io::write_pose_fields(csv, poses[i]);
        csv.end_row();
        ++written;
      }
      sensors::write_stereo_calibration((folder / "calibration.yml").string(),
                                        sensors::ideal_calibration(options.camera));
      io::write_file_atomically((folder / "poses.csv").string(), table.str());
    }
    report_progress(tool.progress(), fast ? "casting" : "rendering", poses.size(), poses.size());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    tool.note(std::to_string(poses.size()) + " views, " +
              (fast ? std::to_string(written) + " points" : std::to_string(written) + " pairs") + "; " +
              std::to_string(rays) + " rays in " + io::format_double(std::round(seconds * 100) / 100) + " s (" +
              io::format_double(std::round(rays / std::max(seconds, 1e-9) / 1e4) / 100) + " Mrays/s)");
  });
}
