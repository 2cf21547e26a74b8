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
const cv::Scalar kOutside(245, 245, 245);  // frame beyond the grid, where only paths are drawn
const cv::Scalar kInk(0, 0, 0);
const cv::Scalar kPaper(255, 255, 255);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kText = 0.45;

// Paths and marks in colours far from viridis, so they read on any layer.
const cv::Scalar kPathColours[] = {cv::Scalar(40, 40, 230), cv::Scalar(230, 120, 30), cv::Scalar(30, 200, 240),
                                   cv::Scalar(200, 60, 200)};
const cv::Scalar kMarkColours[] = {cv::Scalar(0, 140, 255), cv::Scalar(255, 0, 255), cv::Scalar(255, 255, 0),
                                   cv::Scalar(0, 0, 255), cv::Scalar(255, 255, 255), cv::Scalar(0, 0, 0)};
const cv::MarkerTypes kMarkShapes[] = {cv::MARKER_TRIANGLE_UP, cv::MARKER_SQUARE,  cv::MARKER_DIAMOND,
                                       cv::MARKER_STAR,        cv::MARKER_CROSS,   cv::MARKER_TILTED_CROSS,
                                       cv::MARKER_TRIANGLE_DOWN};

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

// The next length of the 1, 2, 5 series above `step`.
double next_nice(double step) {
  const double p = std::pow(10.0, std::floor(std::log10(step) + 1e-9));
  const double m = step / p;
  return (m < 1.5 ? 2.0 : m < 3.5 ? 5.0 : 10.0) * p;
}

// Tick labels with as many decimals as the step needs, so 500010 stays whole
// and 0.5 keeps its digit.
std::string tick_label(double v, double step) {
  const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, std::abs(v) < 0.5 * step * 1e-6 ? 0.0 : v);
  return buf;
}

int text_width(const std::string& text, double size = kText) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, size, 1, &baseline).width;
}

void put(cv::Mat& image, const std::string& text, cv::Point at, double size = kText) {
  cv::putText(image, text, at, kFont, size, kInk, 1, cv::LINE_AA);
}

cv::Vec3b colour_of(const cv::Mat& lut, double t) {
  const int index = std::clamp(static_cast<int>(std::lround(t * 255.0)), 0, 255);
  return lut.at<cv::Vec3b>(0, index);
}

// Categories are spread evenly over the colour map, so the legend reads as
// the continuous scale does.
double category_position(std::size_t k, std::size_t n) { return n <= 1 ? 0.5 : static_cast<double>(k) / (n - 1); }

// Liang-Barsky: clips the segment a-b to the box [lo, hi]; false when nothing is left.
bool clip_segment(Eigen::Vector2d& a, Eigen::Vector2d& b, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  double t0 = 0.0, t1 = 1.0;
  const Eigen::Vector2d d = b - a;
  for (int axis = 0; axis < 2; ++axis) {
    for (int side = 0; side < 2; ++side) {
      const double p = side == 0 ? -d[axis] : d[axis];
      const double q = side == 0 ? a[axis] - lo[axis] : hi[axis] - a[axis];
      if (p == 0.0) {
        if (q < 0.0) return false;
        continue;
      }
      const double t = q / p;
      if (p < 0.0)
        t0 = std::max(t0, t);
      else
        t1 = std::min(t1, t);
      if (t0 > t1) return false;
    }
  }
  const Eigen::Vector2d start = a;
  a = start + t0 * d;
  b = start + t1 * d;
  return true;
}

cv::Point pixel(const Eigen::Vector2d& p) {
  return cv::Point(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
}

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
  const double mpp = g.cell / scale;  // metres a pixel
  const double gx1 = g.x_min + static_cast<double>(g.nx) * g.cell, gy1 = g.y_min + static_cast<double>(g.ny) * g.cell;

  const bool categorical = !layer.categories.empty();
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : layer.values)
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (categorical) lo = 0.0, hi = static_cast<double>(layer.categories.size() - 1);
  if (options.min) lo = *options.min;
  if (options.max) hi = *options.max;
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0.0, hi = 1.0;  // nothing to show
  if (!(hi > lo)) hi = lo + 1.0;

  // The frame: the grid, widened so that paths and marks (Zamboni turns run
  // outside the survey area) stay in the picture, up to one grid width a side.
  Eigen::Vector2d want_min(g.x_min, g.y_min), want_max(gx1, gy1);
  const double pad = 12.0 * mpp;
  auto include = [&](const Eigen::Vector2d& p) {
    if (!p.allFinite()) return;
    want_min = want_min.cwiseMin(p - Eigen::Vector2d::Constant(pad));
    want_max = want_max.cwiseMax(p + Eigen::Vector2d::Constant(pad));
  };
  for (const auto& path : options.paths)
    for (const auto& p : path) include(p);
  for (const auto& m : options.marks) include(m.position);
  auto widen = [&](double metres, int side_px) {
    const int limit = std::min(side_px, std::max(0, (kMaxImageSide - side_px) / 2));
    return std::clamp(static_cast<int>(std::ceil(metres / mpp - 1e-9)), 0, limit);
  };
  const int left_px = widen(g.x_min - want_min.x(), map_w), right_px = widen(want_max.x() - gx1, map_w);
  const int bottom_px = widen(g.y_min - want_min.y(), map_h), top_px = widen(want_max.y() - gy1, map_h);
  const int frame_w = left_px + map_w + right_px, frame_h = top_px + map_h + bottom_px;
  const double fx0 = g.x_min - left_px * mpp, fy1 = gy1 + top_px * mpp;  // world at the frame's top-left
  const double fx1 = fx0 + frame_w * mpp, fy0 = fy1 - frame_h * mpp;
  auto to_frame = [&](const Eigen::Vector2d& p) { return Eigen::Vector2d((p.x() - fx0) / mpp, (fy1 - p.y()) / mpp); };

  // Axis ticks in world coordinates, spaced so their labels do not collide.
  auto ticks = [](double from, double to, double step) {
    std::vector<double> t;
    for (double v = std::ceil(from / step - 1e-9) * step; v <= to + 1e-9 * step && t.size() < 1000; v += step)
      t.push_back(v);
    return t;
  };
  double x_step = nice_length((fx1 - fx0) / 4.0), y_step = nice_length((fy1 - fy0) / 4.0);
  for (int guard = 0; guard < 20; ++guard, x_step = next_nice(x_step)) {
    const auto t = ticks(fx0, fx1, x_step);
    int widest = 0;
    for (double v : t) widest = std::max(widest, text_width(tick_label(v, x_step)));
    if (static_cast<double>(t.size()) * (widest + 16) <= frame_w) break;
  }
  for (int guard = 0; guard < 20 && (fy1 - fy0) / y_step * 22.0 > frame_h; ++guard) y_step = next_nice(y_step);
  const std::vector<double> x_ticks = ticks(fx0, fx1, x_step), y_ticks = ticks(fy0, fy1, y_step);
  int y_label_w = text_width("y, m");
  for (double v : y_ticks) y_label_w = std::max(y_label_w, text_width(tick_label(v, y_step)));

  // Legend entries: the colour scale's unit, categories, paths, mark kinds.
  const std::string unit = categorical ? std::string() : layer_unit(layer);
  std::vector<std::string> kinds;
  for (const auto& m : options.marks)
    if (std::find(kinds.begin(), kinds.end(), m.kind) == kinds.end()) kinds.push_back(m.kind);
  auto path_name = [&](std::size_t k) {
    return k < options.path_names.size() && !options.path_names[k].empty() ? options.path_names[k]
                                                                            : "path " + std::to_string(k + 1);
  };
  const int bar_w = 20;
  int legend_text_w = std::max({text_width("no data"), text_width(unit), text_width(label(lo)),
                                text_width(label(hi)), text_width(label(0.5 * (lo + hi)))});
  for (const auto& c : layer.categories) legend_text_w = std::max(legend_text_w, text_width(c));
  for (std::size_t k = 0; k < options.paths.size(); ++k) legend_text_w = std::max(legend_text_w, text_width(path_name(k)));
  for (const auto& k : kinds) legend_text_w = std::max(legend_text_w, text_width(k));

  std::string title = layer.name + (options.map_name.empty() ? "" : " of " + options.map_name);
  std::string crs = grid.crs;
  if (crs.size() > 60) crs = crs.substr(0, 57) + "...";
  const std::string subtitle = "cell " + label(g.cell) + " m" +
                               (options.settings.empty() ? "" : ", " + options.settings) +
                               (crs.empty() ? ", local metres (no CRS)" : ", CRS " + crs);

  const int margin = 10, header_h = 70, footer_h = 78;
  const int frame_x = margin + y_label_w + 8, frame_y = header_h;
  const int bar_x = frame_x + frame_w + 16;
  const int legend_rows = static_cast<int>(layer.categories.size() + options.paths.size() + kinds.size());
  const int legend_h = 20 + (categorical ? 0 : std::max(60, std::min(frame_h, 400))) + 24 * legend_rows + 40;
  const int width = std::max({bar_x + bar_w + 8 + legend_text_w + margin, text_width(title, 0.55) + 2 * margin,
                              text_width(subtitle) + 2 * margin});
  const int height = header_h + std::max(frame_h, legend_h) + footer_h;
  cv::Mat image(height, width, CV_8UC3, kPaper);
  put(image, title, cv::Point(margin, 22), 0.55);
  put(image, subtitle, cv::Point(margin, 42));

  cv::Mat lut;
  {
    cv::Mat ramp(1, 256, CV_8UC1);
    for (int i = 0; i < 256; ++i) ramp.at<unsigned char>(0, i) = static_cast<unsigned char>(i);
    cv::applyColorMap(ramp, lut, cv::COLORMAP_VIRIDIS);
  }

  cv::Mat frame = image(cv::Rect(frame_x, frame_y, frame_w, frame_h));
  frame.setTo(kOutside);
  cv::Mat map_roi = frame(cv::Rect(left_px, top_px, map_w, map_h));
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
  if (left_px + right_px + top_px + bottom_px > 0)
    cv::rectangle(frame, cv::Rect(left_px, top_px, map_w, map_h), cv::Scalar(120, 120, 120), 1);

  // Paths, clipped to the frame; white under colour so they read on any layer.
  const int thickness = std::max(1, map_w / 400);
  const Eigen::Vector2d clip_lo(-4.0, -4.0), clip_hi(frame_w + 4.0, frame_h + 4.0);
  auto inside = [&](const Eigen::Vector2d& q) {
    return (q.array() >= clip_lo.array()).all() && (q.array() <= clip_hi.array()).all();
  };
  for (int pass = 0; pass < 2; ++pass) {
    for (std::size_t k = 0; k < options.paths.size(); ++k) {
      const cv::Scalar colour = pass == 0 ? kPaper : kPathColours[k % 4];
      const int t = pass == 0 ? thickness + 2 : thickness;
      const Eigen::Vector2d* previous = nullptr;
      for (const auto& p : options.paths[k]) {
        if (!p.allFinite()) continue;
        if (previous) {
          Eigen::Vector2d a = to_frame(*previous), b = to_frame(p);
          if (clip_segment(a, b, clip_lo, clip_hi)) cv::line(frame, pixel(a), pixel(b), colour, t, cv::LINE_AA);
        }
        previous = &p;
      }
      if (pass == 1)
        for (const auto& p : options.paths[k])
          if (p.allFinite()) {  // the start
            if (inside(to_frame(p)))
              cv::circle(frame, pixel(to_frame(p)), 3 * thickness + 2, colour, cv::FILLED, cv::LINE_AA);
            break;
          }
    }
  }
  const int marker_px = 12;
  auto draw_mark = [&](cv::Mat& target, cv::Point at, std::size_t k) {
    cv::drawMarker(target, at, kInk, kMarkShapes[k % 7], marker_px, 4, cv::LINE_AA);
    cv::drawMarker(target, at, kMarkColours[k % 6], kMarkShapes[k % 7], marker_px, 2, cv::LINE_AA);
  };
  for (const auto& m : options.marks) {
    const Eigen::Vector2d q = to_frame(m.position);
    if (!m.position.allFinite() || !inside(q)) continue;
    draw_mark(frame, pixel(q), static_cast<std::size_t>(std::find(kinds.begin(), kinds.end(), m.kind) - kinds.begin()));
  }
  cv::rectangle(image, cv::Rect(frame_x - 1, frame_y - 1, frame_w + 2, frame_h + 2), kInk, 1);

  // Axis ticks and their labels: x under the frame, y left of it.
  for (double v : x_ticks) {
    const int px = frame_x + static_cast<int>(std::lround((v - fx0) / mpp));
    cv::line(image, cv::Point(px, frame_y + frame_h), cv::Point(px, frame_y + frame_h + 5), kInk, 1);
    const std::string text = tick_label(v, x_step);
    put(image, text, cv::Point(px - text_width(text) / 2, frame_y + frame_h + 20));
  }
  for (double v : y_ticks) {
    const int py = frame_y + static_cast<int>(std::lround((fy1 - v) / mpp));
    cv::line(image, cv::Point(frame_x - 6, py), cv::Point(frame_x - 1, py), kInk, 1);
    const std::string text = tick_label(v, y_step);
    put(image, text, cv::Point(frame_x - 8 - text_width(text), py + 5));
  }
  put(image, "y, m", cv::Point(frame_x - 8 - text_width("y, m"), frame_y - 12));
  const std::string x_caption = "x, m (" + (crs.empty() ? std::string("local, no CRS") : crs) + ")";
  put(image, x_caption, cv::Point(frame_x + std::max(0, (frame_w - text_width(x_caption)) / 2), frame_y + frame_h + 38));

  // Colour bar (or category legend) right of the map, then the no-data
  // swatch, then the paths and the kinds of marks.
  int legend_y = header_h;
  const int text_x = bar_x + bar_w + 6;
  if (categorical) {
    for (std::size_t k = 0; k < layer.categories.size(); ++k) {
      const cv::Vec3b c = colour_of(lut, category_position(k, layer.categories.size()));
      cv::rectangle(image, cv::Rect(bar_x, legend_y, bar_w, 18), cv::Scalar(c[0], c[1], c[2]), cv::FILLED);
      put(image, layer.categories[k], cv::Point(text_x, legend_y + 14));
      legend_y += 24;
    }
  } else {
    if (!unit.empty()) put(image, unit, cv::Point(bar_x, legend_y + 10));
    const int bar_y = legend_y + 18, bar_h = std::max(60, std::min(frame_h, 400));
    for (int y = 0; y < bar_h; ++y) {
      const cv::Vec3b c = colour_of(lut, 1.0 - static_cast<double>(y) / (bar_h - 1));
      cv::line(image, cv::Point(bar_x, bar_y + y), cv::Point(bar_x + bar_w - 1, bar_y + y), cv::Scalar(c[0], c[1], c[2]));
    }
    put(image, label(hi), cv::Point(text_x, bar_y + 10));
    put(image, label(0.5 * (lo + hi)), cv::Point(text_x, bar_y + bar_h / 2 + 5));
    put(image, label(lo), cv::Point(text_x, bar_y + bar_h));
    legend_y = bar_y + bar_h + 12;
  }
  cv::rectangle(image, cv::Rect(bar_x, legend_y, bar_w, 12), kNoData, cv::FILLED);
  put(image, "no data", cv::Point(text_x, legend_y + 11));
  legend_y += 30;
  for (std::size_t k = 0; k < options.paths.size(); ++k) {
    const cv::Point a(bar_x, legend_y), b(bar_x + bar_w, legend_y);
    cv::line(image, a, b, kPaper, thickness + 2, cv::LINE_AA);
    cv::line(image, a, b, kPathColours[k % 4], std::max(2, thickness), cv::LINE_AA);
    put(image, path_name(k), cv::Point(text_x, legend_y + 5));
    legend_y += 24;
  }
  for (std::size_t k = 0; k < kinds.size(); ++k) {
    draw_mark(image, cv::Point(bar_x + bar_w / 2, legend_y), k);
    put(image, kinds[k], cv::Point(text_x, legend_y + 5));
    legend_y += 24;
  }

  // Scale bar under the axis caption: about a quarter of the frame's width.
  const double length_m = nice_length(0.25 * frame_w * mpp);
  const int length_px = std::max(1, static_cast<int>(std::lround(length_m / mpp)));
  const int y = frame_y + frame_h + 54;
  cv::rectangle(image, cv::Rect(frame_x, y, length_px, 6), kInk, cv::FILLED);
  put(image, label(length_m) + " m", cv::Point(frame_x + length_px + 8, y + 8), 0.5);

  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) throw Error("PNG encoding failed");
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace auvsurvey::metrics
