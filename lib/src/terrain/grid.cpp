#include "auvsurvey/terrain/grid.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/parallel.hpp"

namespace auvsurvey::terrain {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

void check_dem(const io::Raster& dem, const char* what) {
  if (dem.cols == 0 || dem.rows == 0 || dem.bands.empty() || dem.bands[0].size() != dem.cols * dem.rows)
    throw Error(std::string(what) + ": the DEM is empty or its band does not match its size");
}

// The lattice of square windows of `window_m` (k whole cells a side) over a
// raster: one cell a window, no bands yet.
io::Raster window_lattice(const io::Raster& raster, double window_m, std::size_t& k) {
  k = static_cast<std::size_t>(std::max(1.0, std::round(window_m / raster.dx)));
  io::Raster out;
  out.cols = raster.cols / k;
  out.rows = raster.rows / k;
  out.x_min = raster.x_min;
  out.y_max = raster.y_max;
  out.dx = raster.dx * static_cast<double>(k);
  out.dy = raster.dy * static_cast<double>(k);
  out.crs_wkt = raster.crs_wkt;
  return out;
}

}  // namespace

void for_each_row(std::size_t rows, const std::function<void(std::size_t)>& fn, const ProgressFn& progress,
                  const std::string& stage) {
  if (rows == 0) return;
  parallel_for(rows, fn, 0, 1, [&](std::size_t done) { report_progress(progress, stage, done, rows); });
  // The last rows may finish on a worker, which never reports.
  report_progress(progress, stage, rows, rows);
}

io::TriangleMesh mesh_from_dem(const io::Raster& dem) {
  check_dem(dem, "mesh_from_dem");
  const auto& h = dem.bands[0];
  io::TriangleMesh mesh;
  std::vector<int> index(dem.cols * dem.rows, -1);
  std::size_t valid = 0;
  for (float z : h) valid += std::isnan(z) ? 0 : 1;
  if (valid > static_cast<std::size_t>(std::numeric_limits<int>::max())) throw Error("DEM has too many cells for a mesh");
  mesh.vertices.reserve(valid);
  for (std::size_t r = 0; r < dem.rows; ++r)
    for (std::size_t c = 0; c < dem.cols; ++c) {
      const float z = h[r * dem.cols + c];
      if (std::isnan(z)) continue;
      index[r * dem.cols + c] = static_cast<int>(mesh.vertices.size());
      mesh.vertices.emplace_back(dem.x_of(c), dem.y_of(r), static_cast<double>(z));
    }
  mesh.faces.reserve(2 * valid);
  for (std::size_t r = 0; r + 1 < dem.rows; ++r)
    for (std::size_t c = 0; c + 1 < dem.cols; ++c) {
      // Row r is north of row r + 1: nw, ne above sw, se.
      const int nw = index[r * dem.cols + c], ne = index[r * dem.cols + c + 1];
      const int sw = index[(r + 1) * dem.cols + c], se = index[(r + 1) * dem.cols + c + 1];
      const int present = (nw >= 0) + (ne >= 0) + (sw >= 0) + (se >= 0);
      if (present == 4) {
        mesh.faces.emplace_back(sw, se, ne);
        mesh.faces.emplace_back(sw, ne, nw);
      } else if (present == 3) {
        if (nw < 0) mesh.faces.emplace_back(sw, se, ne);
        else if (ne < 0) mesh.faces.emplace_back(sw, se, nw);
        else if (sw < 0) mesh.faces.emplace_back(se, ne, nw);
        else mesh.faces.emplace_back(sw, ne, nw);
      }
    }
  return mesh;
}

io::Raster rasterise_top_surface(const io::TriangleMesh& mesh, double x_min, double y_max, double cell,
                                 std::size_t cols, std::size_t rows) {
  io::Raster r;
  r.cols = cols;
  r.rows = rows;
  r.x_min = x_min;
  r.y_max = y_max;
  r.dx = r.dy = cell;
  r.band_names = {"height_m"};
  r.bands.assign(1, std::vector<float>(cols * rows, kNaN));
  std::vector<double> top(cols * rows, -std::numeric_limits<double>::infinity());
  const long long n = static_cast<long long>(mesh.vertices.size());
  for (const auto& f : mesh.faces) {
    if (f.minCoeff() < 0 || f.maxCoeff() >= n) continue;
    const Eigen::Vector3d& a = mesh.vertices[f[0]];
    const Eigen::Vector3d& b = mesh.vertices[f[1]];
    const Eigen::Vector3d& c = mesh.vertices[f[2]];
    const double det = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (std::abs(det) < 1e-300) continue;  // vertical triangles cover no cell centre
    const double lo_x = std::min({a.x(), b.x(), c.x()}), hi_x = std::max({a.x(), b.x(), c.x()});
    const double lo_y = std::min({a.y(), b.y(), c.y()}), hi_y = std::max({a.y(), b.y(), c.y()});
    // Cell centres inside the triangle's bounding box.
    // (Widened by a hair, so that a centre on a vertex is not lost to rounding.)
    const double c0 = std::ceil((lo_x - x_min) / cell - 0.5 - 1e-7), c1 = std::floor((hi_x - x_min) / cell - 0.5 + 1e-7);
    const double r0 = std::ceil((y_max - hi_y) / cell - 0.5 - 1e-7), r1 = std::floor((y_max - lo_y) / cell - 0.5 + 1e-7);
    if (c1 < 0 || r1 < 0 || c0 > static_cast<double>(cols) - 1 || r0 > static_cast<double>(rows) - 1) continue;
    const std::size_t cb = static_cast<std::size_t>(std::max(0.0, c0));
    const std::size_t ce = static_cast<std::size_t>(std::min(static_cast<double>(cols) - 1, c1));
    const std::size_t rb = static_cast<std::size_t>(std::max(0.0, r0));
    const std::size_t re = static_cast<std::size_t>(std::min(static_cast<double>(rows) - 1, r1));
    for (std::size_t row = rb; row <= re; ++row) {
      const double y = y_max - (static_cast<double>(row) + 0.5) * cell;
      for (std::size_t col = cb; col <= ce; ++col) {
        const double x = x_min + (static_cast<double>(col) + 0.5) * cell;
        // Barycentric coordinates; a small tolerance closes cracks on shared edges.
        const double l1 = ((x - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (y - a.y())) / det;
        const double l2 = ((b.x() - a.x()) * (y - a.y()) - (x - a.x()) * (b.y() - a.y())) / det;
        const double l0 = 1.0 - l1 - l2;
        constexpr double eps = -1e-9;
        if (l0 < eps || l1 < eps || l2 < eps) continue;
        const double z = l0 * a.z() + l1 * b.z() + l2 * c.z();
        double& t = top[row * cols + col];
        if (z > t) t = z;
      }
    }
  }
  for (std::size_t i = 0; i < top.size(); ++i)
    if (std::isfinite(top[i])) r.bands[0][i] = static_cast<float>(top[i]);
  return r;
}

namespace {

// The rugosity of window (wr, wc) of k x k cells: `h` points at the DEM's
// row wr * k, and `rows_left` rows from there are the DEM's (the window's
// own, and the next one that its last quads reach), of `cols` columns.
float window_rugosity(const float* h, std::size_t rows_left, std::size_t cols, std::size_t wc, std::size_t k, double dx,
                      double dy, double min_valid) {
  double area = 0.0;
  Eigen::Vector3d vector_area = Eigen::Vector3d::Zero();  // sum of area x upward normal
  std::size_t quads = 0;
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  for (std::size_t r = 0; r < k; ++r)
    for (std::size_t c = wc * k; c < (wc + 1) * k; ++c) {
      const double z = h[r * cols + c];
      if (!std::isnan(z)) {
        // Local coordinates keep the normal equations well conditioned.
        const Eigen::Vector3d p(static_cast<double>(c - wc * k) * dx, -static_cast<double>(r) * dy, 1.0);
        ata += p * p.transpose();
        atb += p * z;
      }
      // The quad whose north-west corner is this cell (it may reach into the next window).
      if (r + 1 >= rows_left || c + 1 >= cols) continue;
      const double nw = z, ne = h[r * cols + c + 1];
      const double sw = h[(r + 1) * cols + c], se = h[(r + 1) * cols + c + 1];
      if (std::isnan(nw) || std::isnan(ne) || std::isnan(sw) || std::isnan(se)) continue;
      const Eigen::Vector3d pnw(0, dy, nw), pne(dx, dy, ne), psw(0, 0, sw), pse(dx, 0, se);
      const Eigen::Vector3d s1 = 0.5 * (pse - psw).cross(pne - psw), s2 = 0.5 * (pne - psw).cross(pnw - psw);
      area += s1.norm() + s2.norm();
      vector_area += s1 + s2;
      ++quads;
    }
  const std::size_t possible = std::min(k, rows_left - 1) * (std::min((wc + 1) * k, cols - 1) - wc * k);
  if (quads == 0 || static_cast<double>(quads) < min_valid * static_cast<double>(possible))
    return kNaN;
  const Eigen::Vector3d plane = ata.ldlt().solve(atb);  // z = a x + b y + c
  // The surface over its projection onto that plane: |n . sum of
  // vector areas| <= sum of areas, so never below 1 (dividing the
  // horizontal area by cos(tilt) instead went below 1 on curved ground).
  Eigen::Vector3d normal(-plane[0], -plane[1], 1.0);
  if (!normal.allFinite()) normal = Eigen::Vector3d::UnitZ();
  const double projected = std::abs(vector_area.dot(normal.normalized()));
  return projected > 0.0 ? static_cast<float>(area / projected) : kNaN;
}

// The mean of the finite values of window (wr, wc), `v` pointing at row wr * k.
float window_average(const float* v, std::size_t cols, std::size_t wc, std::size_t k) {
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t r = 0; r < k; ++r)
    for (std::size_t c = wc * k; c < (wc + 1) * k; ++c) {
      const float x = v[r * cols + c];
      if (std::isnan(x)) continue;
      sum += x;
      ++n;
    }
  return n > 0 ? static_cast<float>(sum / static_cast<double>(n)) : kNaN;
}

}  // namespace

io::Raster dem_rugosity(const io::Raster& dem, double window_m, double min_valid) {
  check_dem(dem, "dem_rugosity");
  if (!(window_m > 0.0) || !std::isfinite(window_m)) throw UsageError("rugosity window must be positive");
  std::size_t k = 0;
  io::Raster out = window_lattice(dem, window_m, k);
  if (out.cols == 0 || out.rows == 0) throw UsageError("the DEM is smaller than one rugosity window");
  out.band_names = {"rugosity"};
  out.bands.assign(1, std::vector<float>(out.cols * out.rows, kNaN));
  const auto& h = dem.bands[0];
  for_each_row(
      out.rows,
      [&](std::size_t wr) {
        for (std::size_t wc = 0; wc < out.cols; ++wc)
          out.bands[0][wr * out.cols + wc] = window_rugosity(h.data() + wr * k * dem.cols, dem.rows - wr * k, dem.cols,
                                                             wc, k, dem.dx, dem.dy, min_valid);
      },
      {}, "rugosity");
  return out;
}

io::Raster window_mean(const io::Raster& raster, double window_m) {
  check_dem(raster, "window_mean");
  if (!(window_m > 0.0) || !std::isfinite(window_m)) throw UsageError("window must be positive");
  std::size_t k = 0;
  io::Raster out = window_lattice(raster, window_m, k);
  out.band_names = {raster.band_names.empty() ? std::string("mean") : raster.band_names[0]};
  out.bands.assign(1, std::vector<float>(out.cols * out.rows, kNaN));
  for (std::size_t wr = 0; wr < out.rows; ++wr)
    for (std::size_t wc = 0; wc < out.cols; ++wc)
      out.bands[0][wr * out.cols + wc] = window_average(raster.bands[0].data() + wr * k * raster.cols, raster.cols, wc, k);
  return out;
}

BandedWindows::BandedWindows(const io::Raster& dem, double window_m, bool weights, double min_valid)
    : dem_(dem), min_valid_(min_valid), weights_(weights) {
  dem_.bands.clear();
  if (!(window_m > 0.0) || !std::isfinite(window_m)) throw UsageError("rugosity window must be positive");
  rugosity = window_lattice(dem_, window_m, k_);
  if (rugosity.cols == 0 || rugosity.rows == 0) throw UsageError("the DEM is smaller than one rugosity window");
  weight = rugosity;
  rugosity.band_names = {"rugosity"};
  rugosity.bands.assign(1, std::vector<float>(rugosity.cols * rugosity.rows, kNaN));
  if (weights_) {
    weight.band_names = {"reef_weight"};
    weight.bands.assign(1, std::vector<float>(weight.cols * weight.rows, kNaN));
  }
}

void BandedWindows::add_band(std::size_t row0, std::size_t rows, const float* h, const float* w) {
  if (row0 % k_ != 0 || (rows % k_ != 0 && row0 + rows != dem_.rows) || row0 + rows > dem_.rows)
    throw Error("BandedWindows: a band of rows " + std::to_string(row0) + " to " + std::to_string(row0 + rows) +
                " does not hold whole windows of " + std::to_string(k_) + " rows");
  const std::size_t wr0 = row0 / k_, wr1 = std::min(rugosity.rows, (row0 + rows) / k_);
  if (wr1 <= wr0) return;
  for_each_row(
      wr1 - wr0,
      [&](std::size_t i) {
        const std::size_t wr = wr0 + i, offset = (wr * k_ - row0) * dem_.cols;
        for (std::size_t wc = 0; wc < rugosity.cols; ++wc) {
          rugosity.bands[0][wr * rugosity.cols + wc] =
              window_rugosity(h + offset, dem_.rows - wr * k_, dem_.cols, wc, k_, dem_.dx, dem_.dy, min_valid_);
          if (weights_) weight.bands[0][wr * weight.cols + wc] = window_average(w + offset, dem_.cols, wc, k_);
        }
      },
      {}, "rugosity");
}

ReefSandRugosity rugosity_by_reef(const io::Raster& rugosity, const io::Raster& reef, double window_m) {
  return rugosity_by_reef_windows(rugosity, window_mean(reef, window_m));
}

ReefSandRugosity rugosity_by_reef_windows(const io::Raster& rugosity, const io::Raster& weight) {
  if (weight.cols != rugosity.cols || weight.rows != rugosity.rows)
    throw Error("rugosity_by_reef: the rugosity grid and the reef weight's windows differ");
  std::vector<float> on_reef, on_sand;
  for (std::size_t i = 0; i < weight.bands[0].size(); ++i) {
    const float r = rugosity.bands[0][i], w = weight.bands[0][i];
    if (std::isnan(r) || std::isnan(w)) continue;
    if (w >= 0.5f) on_reef.push_back(r);
    else if (w == 0.0f) on_sand.push_back(r);
  }
  return {summarise(on_reef), summarise(on_sand)};
}

io::Raster smooth_dem(const io::Raster& dem, double width_m) {
  check_dem(dem, "smooth_dem");
  const std::size_t half = static_cast<std::size_t>(std::max(0.0, std::round(0.5 * width_m / dem.dx)));
  io::Raster out = dem;
  const std::size_t cols = dem.cols, rows = dem.rows;
  // Summed-area tables of heights and of valid counts.
  std::vector<double> sum((cols + 1) * (rows + 1), 0.0), count((cols + 1) * (rows + 1), 0.0);
  const auto& h = dem.bands[0];
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) {
      const float z = h[r * cols + c];
      const double v = std::isnan(z) ? 0.0 : z, n = std::isnan(z) ? 0.0 : 1.0;
      const std::size_t i = (r + 1) * (cols + 1) + c + 1;
      sum[i] = v + sum[i - 1] + sum[i - cols - 1] - sum[i - cols - 2];
      count[i] = n + count[i - 1] + count[i - cols - 1] - count[i - cols - 2];
    }
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) {
      if (std::isnan(h[r * cols + c])) continue;
      const std::size_t r0 = r >= half ? r - half : 0, r1 = std::min(rows, r + half + 1);
      const std::size_t c0 = c >= half ? c - half : 0, c1 = std::min(cols, c + half + 1);
      auto box = [&](const std::vector<double>& t) {
        return t[r1 * (cols + 1) + c1] - t[r0 * (cols + 1) + c1] - t[r1 * (cols + 1) + c0] + t[r0 * (cols + 1) + c0];
      };
      out.bands[0][r * cols + c] = static_cast<float>(box(sum) / box(count));
    }
  return out;
}

Summary summarise(const std::vector<float>& values) {
  std::vector<double> v;
  v.reserve(values.size());
  for (float x : values)
    if (std::isfinite(x)) v.push_back(x);
  Summary s;
  s.count = v.size();
  if (v.empty()) {
    s.min = s.p05 = s.median = s.p95 = s.max = s.mean = std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  std::sort(v.begin(), v.end());
  auto quantile = [&](double q) {
    const double pos = q * static_cast<double>(v.size() - 1);
    const std::size_t i = static_cast<std::size_t>(pos);
    const double f = pos - static_cast<double>(i);
    return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v[i];
  };
  s.min = v.front();
  s.max = v.back();
  s.p05 = quantile(0.05);
  s.median = quantile(0.5);
  s.p95 = quantile(0.95);
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  return s;
}

double rank_correlation(const std::vector<float>& a, const std::vector<float>& b) {
  std::vector<std::pair<double, double>> pairs;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i)
    if (std::isfinite(a[i]) && std::isfinite(b[i])) pairs.emplace_back(a[i], b[i]);
  const std::size_t n = pairs.size();
  if (n < 2) return std::numeric_limits<double>::quiet_NaN();
  auto ranks = [&](bool first) {
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    auto key = [&](std::size_t i) { return first ? pairs[i].first : pairs[i].second; };
    std::sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return key(i) < key(j); });
    std::vector<double> rank(n);
    for (std::size_t i = 0; i < n;) {
      std::size_t j = i;
      while (j + 1 < n && key(order[j + 1]) == key(order[i])) ++j;
      const double mean_rank = 0.5 * static_cast<double>(i + j);  // ties share their mean rank
      for (std::size_t m = i; m <= j; ++m) rank[order[m]] = mean_rank;
      i = j + 1;
    }
    return rank;
  };
  const std::vector<double> ra = ranks(true), rb = ranks(false);
  const double mean = 0.5 * static_cast<double>(n - 1);
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sab += (ra[i] - mean) * (rb[i] - mean);
    saa += (ra[i] - mean) * (ra[i] - mean);
    sbb += (rb[i] - mean) * (rb[i] - mean);
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace auvsurvey::terrain
