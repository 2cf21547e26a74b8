// The PNG quick look. OpenCV stays inside this file.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/metrics/grid.hpp"

namespace auvsurvey::metrics {
namespace {

constexpr int kMaxImageSide = 16384;
const cv::Scalar kNoData(200, 200, 200);
const cv::Scalar kInk(0, 0, 0);
const cv::Scalar kPaper(255, 255, 255);

std::string label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

// A length of 1, 2 or 5 times a power of ten near `target`.
double nice_length(double target) {
  const double p = std::pow(10.0, std::floor(std::log10(target)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * p <= target) return m * p;
  return p;
}

cv::Vec3b colour_of(const cv::Mat& lut, double t) {
  const int index = std::clamp(static_cast<int>(std::lround(t * 255.0)), 0, 255);
  return lut.at<cv::Vec3b>(0, index);
}

// Categories are spread evenly over the colour map, so the legend reads as
// the continuous scale does.
double category_position(std::size_t k, std::size_t n) { return n <= 1 ? 0.5 : static_cast<double>(k) / (n - 1); }

}  // namespace

std::string render_png(const Grid& grid, const PngOptions& options) {
  const Layer& layer = options.layer.empty() ? (grid.layers.empty() ? throw UsageError("the grid has no layers")
                                                                    : grid.layers.front())
                                             : grid.layer(options.layer);
  const Lattice& g = grid.lattice;
  if (g.nx == 0 || g.ny == 0) throw Error("the grid has no cells");
  const int scale = std::max(1, static_cast<int>(std::ceil(static_cast<double>(options.min_width_px) / g.nx)));
  if (g.nx * scale > kMaxImageSide || g.ny * scale > kMaxImageSide)
    throw Error("a PNG of " + std::to_string(g.nx) + " x " + std::to_string(g.ny) +
                " cells is too large to draw; use a coarser --resolution or a smaller --area");
  const int map_w = static_cast<int>(g.nx) * scale, map_h = static_cast<int>(g.ny) * scale;

  const bool categorical = !layer.categories.empty();
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : layer.values)
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (categorical) lo = 0.0, hi = static_cast<double>(layer.categories.size() - 1);
  if (options.min) lo = *options.min;
  if (options.max) hi = *options.max;
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0.0, hi = 1.0;  // nothing to show
  if (!(hi > lo)) hi = lo + 1.0;

  cv::Mat ramp(1, 256, CV_8UC1);
  for (int i = 0; i < 256; ++i) ramp.at<unsigned char>(0, i) = static_cast<unsigned char>(i);
  cv::Mat lut;
  cv::applyColorMap(ramp, lut, cv::COLORMAP_VIRIDIS);

  const int margin = 10, bar_w = 20, legend_w = 150, footer_h = 50, header_h = 30;
  const int width = margin + map_w + margin + bar_w + legend_w;
  const int height = header_h + std::max(map_h, 100) + footer_h;  // room for the legend
  cv::Mat image(height, width, CV_8UC3, kPaper);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  cv::putText(image, layer.name, cv::Point(margin, 20), font, 0.55, kInk, 1, cv::LINE_AA);

  cv::Mat map_roi = image(cv::Rect(margin, header_h, map_w, map_h));
  for (std::size_t j = 0; j < g.ny; ++j) {
    // North up: grid row j (south to north) is image row ny - 1 - j.
    const int row0 = static_cast<int>(g.ny - 1 - j) * scale;
    for (std::size_t i = 0; i < g.nx; ++i) {
      const double v = layer.values[j * g.nx + i];
      cv::Scalar colour = kNoData;
      if (std::isfinite(v)) {
        const double t = categorical ? category_position(static_cast<std::size_t>(v), layer.categories.size())
                                     : (v - lo) / (hi - lo);
        const cv::Vec3b c = colour_of(lut, t);
        colour = cv::Scalar(c[0], c[1], c[2]);
      }
      cv::rectangle(map_roi, cv::Rect(static_cast<int>(i) * scale, row0, scale, scale), colour, cv::FILLED);
    }
  }

  // Paths over the map, clipped to it; white under colour so they read on any layer.
  const cv::Scalar path_colours[] = {cv::Scalar(40, 40, 230), cv::Scalar(230, 120, 30), cv::Scalar(30, 200, 240),
                                     cv::Scalar(200, 60, 200)};
  auto to_pixel = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround((p.x() - g.x_min) / g.cell * scale)),
                     static_cast<int>(std::lround(map_h - (p.y() - g.y_min) / g.cell * scale)));
  };
  const int thickness = std::max(1, map_w / 400);
  for (std::size_t k = 0; k < options.paths.size(); ++k) {
    const auto& path = options.paths[k];
    if (path.empty()) continue;
    std::vector<cv::Point> pixels;
    pixels.reserve(path.size());
    for (const auto& p : path)
      if (p.allFinite()) pixels.push_back(to_pixel(p));
    const cv::Scalar colour = path_colours[k % 4];
    cv::polylines(map_roi, pixels, false, kPaper, thickness + 2, cv::LINE_AA);
    cv::polylines(map_roi, pixels, false, colour, thickness, cv::LINE_AA);
    if (!pixels.empty()) cv::circle(map_roi, pixels.front(), 3 * thickness + 2, colour, cv::FILLED, cv::LINE_AA);
  }

  // Colour bar (or category legend) right of the map, then the no-data swatch.
  const int bar_x = margin + map_w + margin;
  int legend_end = header_h;
  if (categorical) {
    for (std::size_t k = 0; k < layer.categories.size(); ++k) {
      const cv::Vec3b c = colour_of(lut, category_position(k, layer.categories.size()));
      cv::rectangle(image, cv::Rect(bar_x, legend_end, bar_w, 18), cv::Scalar(c[0], c[1], c[2]), cv::FILLED);
      cv::putText(image, layer.categories[k], cv::Point(bar_x + bar_w + 5, legend_end + 14), font, 0.45, kInk, 1,
                  cv::LINE_AA);
      legend_end += 24;
    }
  } else {
    const int bar_h = std::max(60, std::min(map_h, 400));
    for (int y = 0; y < bar_h; ++y) {
      const cv::Vec3b c = colour_of(lut, 1.0 - static_cast<double>(y) / (bar_h - 1));
      cv::line(image, cv::Point(bar_x, header_h + y), cv::Point(bar_x + bar_w - 1, header_h + y),
               cv::Scalar(c[0], c[1], c[2]));
    }
    cv::putText(image, label(hi), cv::Point(bar_x + bar_w + 5, header_h + 12), font, 0.45, kInk, 1, cv::LINE_AA);
    cv::putText(image, label(0.5 * (lo + hi)), cv::Point(bar_x + bar_w + 5, header_h + bar_h / 2 + 5), font, 0.45,
                kInk, 1, cv::LINE_AA);
    cv::putText(image, label(lo), cv::Point(bar_x + bar_w + 5, header_h + bar_h), font, 0.45, kInk, 1, cv::LINE_AA);
    legend_end = header_h + bar_h + 10;
  }
  cv::rectangle(image, cv::Rect(bar_x, legend_end, bar_w, 12), kNoData, cv::FILLED);
  cv::putText(image, "no data", cv::Point(bar_x + bar_w + 5, legend_end + 11), font, 0.45, kInk, 1, cv::LINE_AA);

  // Scale bar under the map: about a quarter of its width.
  const double metres_per_px = g.cell / scale;
  const double length_m = nice_length(0.25 * map_w * metres_per_px);
  const int length_px = std::max(1, static_cast<int>(std::lround(length_m / metres_per_px)));
  const int y = header_h + map_h + 20;
  cv::rectangle(image, cv::Rect(margin, y, length_px, 6), kInk, cv::FILLED);
  cv::putText(image, label(length_m) + " m", cv::Point(margin + length_px + 8, y + 8), font, 0.5, kInk, 1, cv::LINE_AA);

  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) throw Error("PNG encoding failed");
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace auvsurvey::metrics
