// stereo2cloud: dense stereo (OpenCV SGBM) to a point cloud with its camera pose.
#include <auvsurvey/cli/tool.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/sensors/stereo.hpp>

using namespace auvsurvey;

int main(int argc, char** argv) {
  cli::Tool tool("stereo2cloud", "Turn rectified or calibrated stereo pairs into point clouds (.pcd) with OpenCV SGBM.");
  CLI::App& app = tool.app();

  std::vector<std::string> images;
  std::string pairs, calibration_path, output, disparity_out, depth_out, ground_truth, metrics_out;
  std::string mode = "sgbm", unit = "auto", encoding = "binary";
  std::vector<double> pose_values;
  bool rectified = false, no_color = false;
  sensors::MatcherOptions matcher;
  sensors::CloudOptions cloud_options;
  cloud_options.min_range = 0.2;
  cloud_options.max_range = 10.0;
  cloud_options.voxel = 0.0;
  double bad_threshold = 2.0;

  app.add_option("images", images, "Left and right image of one pair ('-': stdin for one of them)")->expected(0, 2);
  app.add_option("--pairs", pairs, "Stereo pair table: left_image, right_image and pose columns (auvsurvey-formats(5))");
  app.add_option("-c,--calibration", calibration_path,
                 "Calibration: OpenCV FileStorage YAML/XML (M1 D1 M2 D2 R T and/or R1 R2 P1 P2) or Middlebury calib.txt")
      ->required();
  app.add_option("-o,--output", output, "Cloud to write (.pcd, '-' for stdout); with --pairs, a folder")->required();
  app.add_option("--calibration-unit", unit, "Unit of the calibration's translations: m, cm, mm or in (auto: m for FileStorage, mm for Middlebury)")
      ->check(CLI::IsMember({"auto", "m", "cm", "mm", "in"}))->capture_default_str();
  app.add_flag("--rectified", rectified, "Images are already rectified: use P1/P2 (or M1/M2) as they are, no remapping");
  cli::add_vector_option(app, "--pose", pose_values, 6, "Left camera pose X,Y,Z,ROLL,PITCH,YAW (m, rad) of a single pair");
  app.add_option("--mode", mode, "SGBM mode")->check(CLI::IsMember({"sgbm", "hh", "sgbm3way", "hh4"}))->capture_default_str();
  app.add_option("--min-disparity", matcher.min_disparity, "Smallest disparity searched, pixels")->capture_default_str();
  app.add_option("--num-disparities", matcher.num_disparities,
                 "Disparity search range, a multiple of 16 (default 96, or the calibration's ndisp rounded up)");
  app.add_option("--block-size", matcher.block_size, "Matching block size, odd")->capture_default_str();
  app.add_option("--p1", matcher.p1, "SGBM smoothness penalty P1 (0: 8 x block-size^2)")->capture_default_str();
  app.add_option("--p2", matcher.p2, "SGBM smoothness penalty P2 (0: 32 x block-size^2)")->capture_default_str();
  app.add_option("--uniqueness", matcher.uniqueness, "Uniqueness ratio, percent")->capture_default_str();
  app.add_option("--speckle-window", matcher.speckle_window, "Speckle filter: largest blob removed, pixels (0: off)")
      ->capture_default_str();
  app.add_option("--speckle-range", matcher.speckle_range, "Speckle filter: disparity variation within a blob, pixels")
      ->capture_default_str();
  app.add_option("--disp12-max-diff", matcher.disp12_max_diff, "SGBM's internal left-right check, pixels (-1: off)")
      ->capture_default_str();
  app.add_option("--lr-check", matcher.lr_check,
                 "Explicit left-right consistency check: tolerance in pixels (negative: off)")->capture_default_str();
  std::string border = "none";
  app.add_option("--border", border,
                 "The left band SGBM cannot search (min-disparity + num-disparities columns): none leaves it "
                 "unmatched, pad matches it where the scene allows")
      ->check(CLI::IsMember({"none", "pad"}))->capture_default_str();
  app.add_option("--min-range", cloud_options.min_range, "Drop points nearer than this, metres")
      ->check(cli::non_negative())->capture_default_str();
  app.add_option("--max-range", cloud_options.max_range, "Drop points farther than this, metres (0: no limit)")
      ->capture_default_str();
  app.add_option("--expected-range", cloud_options.expected_depth,
                 "Range gate: the seafloor's expected depth along the optical axis, metres (a downward camera's "
                 "altitude; 0: no gate)")
      ->check(cli::non_negative())->capture_default_str();
  double gate_width = 0.0;
  app.add_option("--range-gate", gate_width,
                 "Range gate: keep points whose depth lies within this many metres of --expected-range "
                 "(default: half of it)")
      ->check(cli::positive());
  app.add_option("--voxel", cloud_options.voxel, "VoxelGrid leaf size in metres, on the world grid (0: keep every point)")
      ->check(cli::non_negative())->capture_default_str();
  app.add_option("--outlier-neighbours", cloud_options.outlier_neighbours,
                 "Statistical outlier filter (after --voxel): neighbours of each point (0: off)")
      ->check(CLI::Range(0, 1000))->capture_default_str();
  app.add_option("--outlier-std", cloud_options.outlier_std,
                 "Statistical outlier filter: drop points beyond the mean neighbour distance plus this many s.d.")
      ->check(cli::positive())->capture_default_str();
  app.add_flag("--no-color", no_color, "Write x y z only, without the left image's colour");
  app.add_option("--encoding", encoding, "PCD encoding")->check(CLI::IsMember({"ascii", "binary", "binary_compressed"}))
      ->capture_default_str();
  app.add_option("--disparity-out", disparity_out,
                 "Disparity image of the rectified left view: .png (16-bit, px x 256), .tif or .pfm (float px)");
  std::string disparity_view;
  app.add_option("--disparity-view", disparity_view,
                 "Disparity as a false-colour 8-bit picture to look at (Turbo map, 1st to 99th percentile)");
  app.add_option("--depth-out", depth_out, "Depth image (z, metres): .png (16-bit, mm), .tif or .pfm (float m)");
  app.add_option("--ground-truth", ground_truth, "Ground-truth disparity (PFM, inf = none) to score the disparity against");
  app.add_option("--metrics-out", metrics_out, "Where to write the scores (CSV; '-' stdout; default stderr as text)");
  app.add_option("--bad-threshold", bad_threshold, "Disparity error counted as bad, pixels")->capture_default_str();

  // SGBM never matches the left band; say so, since it looks like missing data.
  auto note_band = [&](int columns, int width) {
    if (columns <= 0 || width <= 0) return;
    tool.note("the left " + std::to_string(columns) + " of " + std::to_string(width) + " columns (" +
              std::to_string(100 * columns / width) + " %) cannot be matched (min-disparity + num-disparities); " +
              "narrow --num-disparities to the depth range or use --border pad");
  };
  // What the range gate and the outlier filter dropped, when they ran.
  auto filtered_text = [&](std::size_t gated, std::size_t outliers) {
    std::string text;
    if (cloud_options.expected_depth > 0.0) text += std::to_string(gated) + " points outside the range gate, ";
    if (cloud_options.outlier_neighbours > 0) text += std::to_string(outliers) + " statistical outliers dropped, ";
    return text;
  };
  return tool.run(argc, argv, [&] {
    if (pairs.empty() ? images.size() != 2 : !images.empty()) throw UsageError("give either two images or --pairs");
    if (!pairs.empty() && (!disparity_out.empty() || !disparity_view.empty() || !depth_out.empty() || !ground_truth.empty() || !pose_values.empty()))
      throw UsageError("--disparity-out, --disparity-view, --depth-out, --ground-truth and --pose apply to a single pair");
    if (!metrics_out.empty() && ground_truth.empty()) throw UsageError("--metrics-out needs --ground-truth");
    std::vector<std::string> inputs = images;
    for (const auto& i : {calibration_path, ground_truth, pairs})
      if (!i.empty()) inputs.push_back(i);
    for (const auto& o : {output, disparity_out, depth_out, disparity_view, metrics_out})
      for (const auto& i : inputs)
        if (!o.empty()) io::refuse_output_over_input(o, i);
    if (app.count("--range-gate") && !(cloud_options.expected_depth > 0.0))
      throw UsageError("--range-gate needs --expected-range");
    if (app.count("--outlier-std") && cloud_options.outlier_neighbours == 0)
      throw UsageError("--outlier-std needs --outlier-neighbours");
    cloud_options.gate_width = app.count("--range-gate") ? gate_width : 0.5 * cloud_options.expected_depth;
    cloud_options.validate();
    matcher.mode = sensors::parse_sgbm_mode(mode);
    cloud_options.color = !no_color;
    matcher.border = sensors::parse_stereo_border(border);
    const double unit_to_metres = sensors::length_unit_to_metres(unit);
    matcher.validate();  // what was given, before any input is read; again below with the calibration's ndisp
    sensors::StereoCalibration calibration = sensors::read_stereo_calibration(calibration_path, unit_to_metres);
    if (!app.count("--num-disparities") && calibration.ndisp > 0)
      matcher.num_disparities = std::min(1024, (calibration.ndisp + 15) / 16 * 16);
    matcher.validate();
    if (rectified) {
      if (!calibration.has_rectification) {
        sensors::StereoCalibration ideal = calibration;
        if (!calibration.has_extrinsics) throw Error(calibration_path, "--rectified needs P1 P2, or M1 M2 and T");
        ideal.P1.block<3, 3>(0, 0) = calibration.M1;
        ideal.P2.block<3, 3>(0, 0) = calibration.M2;
        ideal.P2(0, 3) = calibration.M1(0, 0) * calibration.T.x();
        calibration = ideal;
        calibration.has_rectification = true;
      }
      calibration.has_intrinsics = false;
      calibration.R1 = calibration.R2 = Eigen::Matrix3d::Identity();
    }
    const io::PcdEncoding pcd_encoding = io::parse_pcd_encoding(encoding);
    const std::string calib_name = display_name(calibration_path);

    if (pairs.empty()) {
      if (images[0] == "-" && images[1] == "-") throw UsageError("only one input can be read from stdin");
      Pose pose;
      if (!pose_values.empty())
        pose = Pose::from_rpy(Eigen::Vector3d(pose_values[0], pose_values[1], pose_values[2]), pose_values[3],
                              pose_values[4], pose_values[5]);
      const sensors::Image8 left = sensors::read_image(images[0]), right = sensors::read_image(images[1]);
      if (left.width != right.width || left.height != right.height)
        throw Error(images[1], "is " + std::to_string(right.width) + " x " + std::to_string(right.height) +
                                   ", the left image is " + std::to_string(left.width) + " x " + std::to_string(left.height));
      const sensors::StereoResult result =
          sensors::stereo_to_cloud(left, right, calibration, pose, matcher, cloud_options, calib_name);
      if (!ground_truth.empty()) {
        sensors::StereoCalibration completed = calibration;
        sensors::complete_rectification(completed, left.width, left.height, calib_name);
        const auto errors = sensors::compare_disparity(result.disparity, sensors::read_pfm(ground_truth),
                                                       sensors::rectified_geometry(completed, calib_name), bad_threshold);
        const std::string csv = sensors::disparity_errors_csv(errors);
        if (metrics_out.empty()) std::cerr << csv;
        else io::write_file_atomically(metrics_out, csv);
      }
      if (!disparity_out.empty()) sensors::write_float_image(disparity_out, result.disparity, 256.0);
      if (!depth_out.empty()) sensors::write_float_image(depth_out, result.depth, 1000.0);
      if (!disparity_view.empty())
        sensors::write_false_color(disparity_view, result.disparity);
      io::write_pcd_file(output, result.cloud, pcd_encoding);
      note_band(result.unmatched_left_columns, result.width);
      tool.note(std::to_string(result.matched_pixels) + " of " + std::to_string(left.size()) + " pixels matched; " +
                filtered_text(result.gated_points, result.outlier_points) +
                std::to_string(result.cloud.points.size()) + " points written");
      return;
    }

    const sensors::PairsReport report = sensors::match_pair_table(pairs, calibration, matcher, cloud_options, output,
                                                                  pcd_encoding, calib_name, tool.progress());
    note_band(report.unmatched_left_columns, report.width);
    tool.note(std::to_string(report.clouds) + " clouds, " + filtered_text(report.gated_points, report.outlier_points) +
              std::to_string(report.points) + " points written to " + output);
  });
}
