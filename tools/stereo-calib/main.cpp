// stereo-calib: chessboard stereo calibration to the YAML stereo2cloud reads.
#include <auvsurvey/core/format.hpp>
#include <auvsurvey/cli/tool.hpp>
#include <auvsurvey/io/csv.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/sensors/chessboard.hpp>

#include <sstream>

using namespace auvsurvey;

int main(int argc, char** argv) {
  cli::Tool tool("stereo-calib", "Calibrate a stereo camera from chessboard image pairs (OpenCV stereoCalibrate).");
  CLI::App& app = tool.app();

  std::vector<std::string> images;
  std::string list, output, report;
  std::vector<int> board = {9, 6};
  sensors::ChessboardOptions options;
  app.add_option("images", images, "Image pairs: left1 right1 left2 right2 ...");
  app.add_option("-l,--list", list, "OpenCV image list (stereo_calib.xml: 'imagelist' of left, right names)");
  app.add_option("-o,--output", output, "Calibration to write (OpenCV FileStorage YAML; '-' for stdout)")->required();
  app.add_option("--board", board, "Inner corners of the chessboard: COLS ROWS")
      ->expected(2)->check(CLI::Range(2, 100))->capture_default_str();
  app.add_option("--square-size", options.square_size, "Edge of one chessboard square, metres (the unit of T)")
      ->check(cli::positive_at_most(10.0))->required();
  bool free_aspect = false;
  app.add_flag("--free-aspect", free_aspect, "Estimate fx and fy separately instead of assuming square pixels");
  app.add_option("--max-view-rms", options.max_view_rms,
                 "Drop pairs whose reprojection RMS exceeds this (px) and calibrate again (0: keep all)")
      ->check(cli::non_negative())->capture_default_str();
  app.add_option("--report", report, "Write RMS, focal length and rectified row error as CSV ('-': stdout)");

  return tool.run(argc, argv, [&] {
    if (list.empty() == images.empty()) throw UsageError("give either --list or image pairs on the command line");
    if (images.size() % 2 != 0) throw UsageError("images must come in left, right pairs");
    options.fix_aspect_ratio = !free_aspect;
    options.cols = board[0];
    options.rows = board[1];
    std::vector<sensors::ImagePair> pairs;
    if (!list.empty()) pairs = sensors::read_image_list(list);
    for (std::size_t i = 0; i + 1 < images.size(); i += 2) pairs.emplace_back(images[i], images[i + 1]);
    std::vector<std::string> inputs = {list};
    for (const auto& p : pairs) inputs.insert(inputs.end(), {p.first, p.second});
    for (const auto& o : {output, report})
      for (const auto& i : inputs)
        if (!o.empty() && !i.empty()) io::refuse_output_over_input(o, i);
    const auto result = sensors::calibrate_chessboard(pairs, options, tool.progress());
    for (const auto& r : result.rejected) tool.note("board not found in both images of " + r + "; pair skipped");
    for (const auto& r : result.outliers) tool.note("reprojection RMS of " + r + " is above --max-view-rms; pair dropped");
    std::ostringstream csv;
    io::CsvWriter w(csv, {"pairs_used", "pairs_rejected", "pairs_dropped", "rms_px", "fx_px", "fy_px", "baseline_m",
                          "mean_row_error_px", "max_row_error_px"});
    w << result.pairs_used << result.rejected.size() << result.outliers.size() << result.rms_px << result.calibration.M1(0, 0)
      << result.calibration.M1(1, 1) << result.calibration.T.norm() << result.mean_row_error_px
      << result.max_row_error_px;
    w.end_row();
    if (!report.empty()) io::write_file_atomically(report, csv.str());
    sensors::write_stereo_calibration(output, result.calibration);
    tool.note("RMS " + human_number(result.rms_px) + " px from " + std::to_string(result.pairs_used) +
              " pairs; fx " + human_number(result.calibration.M1(0, 0)) + " px; rectified row error mean " +
              human_number(result.mean_row_error_px) + " px, max " + human_number(result.max_row_error_px) +
              " px");
  });
}
