// The footprint approximation of information gain (infogain.hpp, GainMethod).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/metrics/infogain.hpp"

namespace auvsurvey::metrics {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

const char* gain_method_name(GainMethod method) { return method == GainMethod::footprint ? "footprint" : "exact"; }

GainMethod gain_method_from_name(const std::string& name) {
  if (name == "exact") return GainMethod::exact;
  if (name == "footprint") return GainMethod::footprint;
  throw UsageError("gain method must be exact or footprint, not '" + name + "'");
}

FootprintGain footprint_gains(const map::OccupancyMap& map, const Lattice& lattice, const InfoGainOptions& options) {
  options.validate();
  const double ln2 = std::log(2.0);
  const std::size_t rays = static_cast<std::size_t>(options.camera.width / options.stride) *
                           static_cast<std::size_t>(options.camera.height / options.stride);
  // The footprint on a floor `altitude` below the camera: half extents along
  // the camera's x (right of heading) and y (aft).
  const double hw = options.altitude * 0.5 * options.camera.width / options.camera.fx;
  const double hh = options.altitude * 0.5 * options.camera.height / options.camera.fy;
  const double reach = std::hypot(hw, hh) + options.surface_radius + 2.0 * map.resolution();
  const map::TopSurface top =
      map.top_surface(Eigen::Vector2d(lattice.x_min - reach, lattice.y_min - reach),
                      Eigen::Vector2d(lattice.x_min + lattice.nx * lattice.cell + reach,
                                      lattice.y_min + lattice.ny * lattice.cell + reach));
  const std::size_t nx = top.nx, ny = top.ny;
  const double res = top.resolution;
  // Row prefix sums of E and of the columns with an occupied voxel.
  std::vector<double> prefix((nx + 1) * ny, 0.0);
  std::vector<std::uint32_t> hits((nx + 1) * ny, 0);
  for (std::size_t j = 0; j < ny; ++j)
    for (std::size_t i = 0; i < nx; ++i) {
      const float p = top.probability[j * nx + i];
      const bool known = !std::isnan(p);
      prefix[j * (nx + 1) + i + 1] = prefix[j * (nx + 1) + i] + (known ? binary_entropy(p) : ln2);
      hits[j * (nx + 1) + i + 1] = hits[j * (nx + 1) + i] + (known ? 1u : 0u);
    }

  FootprintGain out;
  out.gains.resize(lattice.size());
  out.camera_z.assign(lattice.size(), kNaN);
  // The local top surface: the highest within surface_radius (a square), as local_surface_z.
  auto column_index = [&](double v, double origin) { return std::floor((v - origin) / res + 0.5); };
  double highest = kNaN;
  for (std::size_t k = 0; k < lattice.size(); ++k) {
    const double x = lattice.x_of(k % lattice.nx), y = lattice.y_of(k / lattice.nx), r = options.surface_radius;
    const long i0 = std::max(0L, long(column_index(x - r, top.x0))), i1 = std::min(long(nx) - 1, long(column_index(x + r, top.x0)));
    const long j0 = std::max(0L, long(column_index(y - r, top.y0))), j1 = std::min(long(ny) - 1, long(column_index(y + r, top.y0)));
    double z = kNaN;
    for (long j = j0; j <= j1; ++j)
      for (long i = i0; i <= i1; ++i) {
        const float v = top.z[j * nx + i];
        if (!std::isnan(v) && !(v <= z)) z = v;
      }
    out.camera_z[k] = z;
    if (!std::isnan(z) && !(z <= highest)) highest = z;
  }
  if (options.hold_z) highest = *options.hold_z;
  if (std::isnan(highest))
    throw Error("the map has no occupied voxel under the grid, so no seafloor to hold the altitude above");
  for (auto& z : out.camera_z) z = (std::isnan(z) ? highest : z) + options.altitude;

  // The footprint's axes in the world (core/pose.hpp downward_camera_pose).
  const Eigen::Vector2d u(std::sin(options.yaw), -std::cos(options.yaw)), v(-std::cos(options.yaw), -std::sin(options.yaw));
  const double half_y = hw * std::abs(u.y()) + hh * std::abs(v.y());
  for (std::size_t k = 0; k < lattice.size(); ++k) {
    const double cx = lattice.x_of(k % lattice.nx), cy = lattice.y_of(k / lattice.nx);
    double sum = 0.0, count = 0.0, hit = 0.0;
    const long r0 = long(std::ceil((cy - half_y - top.y0) / res)), r1 = long(std::floor((cy + half_y - top.y0) / res));
    for (long j = r0; j <= r1; ++j) {
      const double dy = top.y0 + j * res - cy;
      // The row's span inside both slabs |d.u| <= hw, |d.v| <= hh.
      double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
      bool empty = false;
      auto slab = [&](const Eigen::Vector2d& axis, double half) {
        if (std::abs(axis.x()) < 1e-12) {
          if (std::abs(dy * axis.y()) > half) empty = true;
          return;
        }
        double a = (-half - dy * axis.y()) / axis.x(), b = (half - dy * axis.y()) / axis.x();
        if (a > b) std::swap(a, b);
        lo = std::max(lo, a), hi = std::min(hi, b);
      };
      slab(u, hw);
      slab(v, hh);
      if (empty || lo > hi) continue;
      const long c0 = long(std::ceil((cx + lo - top.x0) / res)), c1 = long(std::floor((cx + hi - top.x0) / res));
      if (c1 < c0) continue;
      count += double(c1 - c0 + 1);
      if (j < 0 || j >= long(ny)) {
        sum += (c1 - c0 + 1) * ln2;
        continue;
      }
      const long a = std::clamp(c0, 0L, long(nx)), b = std::clamp(c1 + 1, 0L, long(nx));
      const std::size_t row = std::size_t(j) * (nx + 1);
      sum += prefix[row + b] - prefix[row + a] + double((c1 - c0 + 1) - (b - a)) * ln2;
      hit += double(hits[row + b] - hits[row + a]);
    }
    ViewGain& g = out.gains[k];
    g.rays = rays;
    if (count == 0.0) {
      g.gain_nats = rays * ln2;
      continue;
    }
    g.gain_nats = rays * (sum / count);
    g.rays_hit = static_cast<std::size_t>(std::llround(rays * (hit / count)));
  }
  return out;
}

double spearman(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size() || a.size() < 2) return kNaN;
  auto ranks = [](const std::vector<double>& v) {
    std::vector<std::size_t> order(v.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return v[x] < v[y]; });
    std::vector<double> r(v.size());
    for (std::size_t s = 0; s < order.size();) {
      std::size_t e = s;
      while (e + 1 < order.size() && v[order[e + 1]] == v[order[s]]) ++e;
      for (std::size_t t = s; t <= e; ++t) r[order[t]] = 0.5 * (s + e);
      s = e + 1;
    }
    return r;
  };
  const std::vector<double> ra = ranks(a), rb = ranks(b);
  const double n = static_cast<double>(a.size());
  const double ma = std::accumulate(ra.begin(), ra.end(), 0.0) / n, mb = std::accumulate(rb.begin(), rb.end(), 0.0) / n;
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (std::size_t k = 0; k < ra.size(); ++k) {
    sab += (ra[k] - ma) * (rb[k] - mb);
    saa += (ra[k] - ma) * (ra[k] - ma);
    sbb += (rb[k] - mb) * (rb[k] - mb);
  }
  return saa > 0.0 && sbb > 0.0 ? sab / std::sqrt(saa * sbb) : kNaN;
}

}  // namespace auvsurvey::metrics
