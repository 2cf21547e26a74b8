// How terrain-make's synthetic reef compares with the real reef DEM in
// ../shared/data (reef-phr, SfM at 1 cm): the surface-area rugosity of
// windows of 0.25, 0.5 and 1 m at 1 cm (terrain::dem_rugosity, the Friedman
// ratio), and the roughness spectrum as the RMS height about each window's
// least-squares plane against the window's edge (a self-affine surface has
// RMS proportional to edge^H: H is the Hurst exponent, and 2^-H the gain of
// amplitude per halving of wavelength, which synthetic.cpp calls kReefGain).
//
//   build/bench/bench_terrain_realism [shared-data-directory]
//
// Not a timing benchmark: an experiment whose figures set and check the
// synthetic terrain's constants (Makefile.data: terrain-realism).
#include <auvsurvey/io/raster.hpp>
#include <auvsurvey/terrain/grid.hpp>
#include <auvsurvey/terrain/synthetic.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

using namespace auvsurvey;

namespace {

// Median over windows of edge k cells (at least 90 % valid) of the RMS
// residual about the least-squares plane.
double median_plane_rms(const io::Raster& dem, std::size_t k) {
  std::vector<float> rms;
  const auto& h = dem.bands[0];
  for (std::size_t r0 = 0; r0 + k <= dem.rows; r0 += k)
    for (std::size_t c0 = 0; c0 + k <= dem.cols; c0 += k) {
      Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
      Eigen::Vector3d atb = Eigen::Vector3d::Zero();
      double zz = 0.0;
      std::size_t n = 0;
      for (std::size_t r = r0; r < r0 + k; ++r)
        for (std::size_t c = c0; c < c0 + k; ++c) {
          const double z = h[r * dem.cols + c];
          if (std::isnan(z)) continue;
          const Eigen::Vector3d p(static_cast<double>(c - c0) * dem.dx, static_cast<double>(r - r0) * dem.dy, 1.0);
          ata += p * p.transpose();
          atb += p * z;
          zz += z * z;
          ++n;
        }
      if (n < 0.9 * static_cast<double>(k * k) || n < 4) continue;
      const Eigen::Vector3d plane = ata.ldlt().solve(atb);
      // Residual sum of squares: z.z - 2 plane.A^T z + plane.A^T A plane.
      const double rss = zz - 2.0 * plane.dot(atb) + plane.dot(ata * plane);
      rms.push_back(static_cast<float>(std::sqrt(std::max(0.0, rss) / static_cast<double>(n))));
    }
  if (rms.empty()) return NAN;
  return terrain::summarise(rms).median;
}

void report(const char* name, const io::Raster& dem) {
  std::printf("%s: %zu x %zu at %.3f m\n", name, dem.cols, dem.rows, dem.dx);
  for (double w : {0.25, 0.5, 1.0}) {
    const io::Raster r = terrain::dem_rugosity(dem, w);
    const terrain::Summary s = terrain::summarise(r.bands[0]);
    std::printf("  rugosity %.2f m windows (%zu): min %.3f, 5%% %.3f, median %.3f, 95%% %.3f, max %.3f\n", w, s.count,
                s.min, s.p05, s.median, s.p95, s.max);
  }
  std::printf("  plane RMS by window edge:");
  double previous = NAN;
  for (std::size_t k : {4, 8, 16, 32, 64}) {
    const double rms = median_plane_rms(dem, k);
    std::printf(" %.2f m %.4f m", static_cast<double>(k) * dem.dx, rms);
    if (std::isfinite(previous)) std::printf(" (x%.2f)", rms / previous);
    previous = rms;
    std::printf(";");
  }
  std::printf("\n");
}

// terrain-make's DEM of `kind` at `res`, `width` x `length`, from (x0, y0).
io::Raster synthetic_dem(terrain::SeafloorKind kind, double x0, double y0, double width, double length, double res) {
  terrain::SyntheticOptions o;
  o.kind = kind;
  o.x_min = x0;
  o.y_min = y0;
  o.width_m = width;
  o.length_m = length;
  o.resolution_m = res;
  o.mesh_resolution_m = 0.5;
  o.texture_resolution_m = 0.5;
  return terrain::make_synthetic_terrain(o).dem;
}

// The DEM averaged over f x f blocks (a block with any no-data cell is no data).
io::Raster block_average(const io::Raster& dem, std::size_t f) {
  io::Raster out = dem;
  out.cols = dem.cols / f;
  out.rows = dem.rows / f;
  out.dx = dem.dx * static_cast<double>(f);
  out.dy = dem.dy * static_cast<double>(f);
  out.bands.assign(1, std::vector<float>(out.cols * out.rows));
  for (std::size_t r = 0; r < out.rows; ++r)
    for (std::size_t c = 0; c < out.cols; ++c) {
      double sum = 0.0;
      for (std::size_t i = 0; i < f; ++i)
        for (std::size_t j = 0; j < f; ++j) sum += dem.bands[0][(r * f + i) * dem.cols + c * f + j];
      out.bands[0][r * out.cols + c] = static_cast<float>(sum / static_cast<double>(f * f));
    }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string shared = argc > 1 ? argv[1] : "../shared/data";
  const std::string reef = shared + "/reef-phr/PHR_080619PM_DEM_1cm.tif";
  if (std::filesystem::exists(reef)) {
    const io::Raster real = io::read_raster(reef);
    report("real reef (reef-phr SfM DEM)", real);
    // terrain-make's default DEM cell is 2 cm: the same reef at 2 cm.
    report("real reef averaged to 2 cm", block_average(real, 2));
    report("real reef averaged to 4 cm", block_average(real, 4));
  } else {
    std::printf("real reef: %s not found, skipped\n", reef.c_str());
  }
  // The synthetic reef at the same resolution and a strip of the same size:
  // the even terrain (reef weight 0.6 to 0.9 everywhere).
  report("synthetic even reef (1.1 x 25 m strip)", synthetic_dem(terrain::SeafloorKind::even, 10, 10, 1.1, 25, 0.01));
  report("synthetic even reef at 2 cm (terrain-make's default)",
         synthetic_dem(terrain::SeafloorKind::even, 10, 10, 1.1, 25, 0.02));
  report("synthetic even reef at 4 cm", synthetic_dem(terrain::SeafloorKind::even, 10, 10, 1.1, 25, 0.04));
  report("synthetic uneven site (8 x 8 m, sand and reef)", synthetic_dem(terrain::SeafloorKind::uneven, 0, 0, 8, 8, 0.01));
  return 0;
}
