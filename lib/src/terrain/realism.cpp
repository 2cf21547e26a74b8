#include "auvsurvey/terrain/realism.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <opencv2/core.hpp>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/csv.hpp"

namespace auvsurvey::terrain {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

double median_of(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

void check_profile(const HeightProfile& p) {
  if (p.distance_m.size() != p.height_m.size() || p.distance_m.size() < 8)
    throw Error("a height profile needs at least 8 points with a distance and a height each");
  for (std::size_t i = 0; i < p.distance_m.size(); ++i) {
    if (!std::isfinite(p.distance_m[i]) || !std::isfinite(p.height_m[i]))
      throw Error("a height profile holds a non-finite distance or height");
    if (i > 0 && !(p.distance_m[i] > p.distance_m[i - 1]))
      throw Error("a height profile's distances must increase");
  }
}

// Residuals of z about its least-squares line over equally spaced samples.
std::vector<double> detrend(const double* z, std::size_t n) {
  double st = 0, sz = 0, stt = 0, stz = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i);
    st += t;
    sz += z[i];
    stt += t * t;
    stz += t * z[i];
  }
  const double dn = static_cast<double>(n);
  const double denom = dn * stt - st * st;
  const double slope = denom > 0 ? (dn * stz - st * sz) / denom : 0.0;
  const double intercept = (sz - slope * st) / dn;
  std::vector<double> r(n);
  for (std::size_t i = 0; i < n; ++i) r[i] = z[i] - (intercept + slope * static_cast<double>(i));
  return r;
}

// The profile on a regular lattice of about its own spacing (at most 1 cm
// finer than needed): the pieces' fits and the periodogram need equal steps.
double lattice_step(const HeightProfile& p) { return std::max(median_spacing(p), 1e-4); }

template <class Fn>
double per_piece(const HeightProfile& p, double window_m, Fn figure) {
  const double step = lattice_step(p);
  const std::vector<double> z = resample(p, step);
  const std::size_t n = static_cast<std::size_t>(std::llround(window_m / step));
  if (n < 4 || n > z.size()) return kNaN;
  std::vector<double> values;
  for (std::size_t i = 0; i + n <= z.size(); i += n) values.push_back(figure(detrend(z.data() + i, n)));
  return median_of(values);
}

}  // namespace

double median_spacing(const HeightProfile& p) {
  std::vector<double> d;
  d.reserve(p.distance_m.size());
  for (std::size_t i = 1; i < p.distance_m.size(); ++i) d.push_back(p.distance_m[i] - p.distance_m[i - 1]);
  return median_of(d);
}

std::vector<double> resample(const HeightProfile& p, double step) {
  check_profile(p);
  if (!(step > 0.0)) throw UsageError("a resampling step must be positive");
  const double d0 = p.distance_m.front(), d1 = p.distance_m.back();
  const std::size_t n = static_cast<std::size_t>(std::floor((d1 - d0) / step + 1e-9)) + 1;
  std::vector<double> z(n);
  std::size_t j = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = d0 + static_cast<double>(i) * step;
    while (j + 2 < p.distance_m.size() && p.distance_m[j + 1] < d) ++j;
    const double a = p.distance_m[j], b = p.distance_m[j + 1];
    const double f = std::clamp((d - a) / (b - a), 0.0, 1.0);
    z[i] = p.height_m[j] + f * (p.height_m[j + 1] - p.height_m[j]);
  }
  return z;
}

double chain_rugosity(const HeightProfile& p, double step) {
  check_profile(p);
  // A chain finer than the samples would measure the interpolation, not the ground.
  if (median_spacing(p) > step / 0.77) return kNaN;
  const std::vector<double> z = resample(p, step);
  if (z.size() < 2) return kNaN;
  double chain = 0.0;
  for (std::size_t i = 1; i < z.size(); ++i) chain += std::hypot(step, z[i] - z[i - 1]);
  return chain / (step * static_cast<double>(z.size() - 1));
}

double detrended_sd(const HeightProfile& p, double window_m) {
  return per_piece(p, window_m, [](const std::vector<double>& r) {
    double ss = 0.0;
    for (double v : r) ss += v * v;
    return std::sqrt(ss / static_cast<double>(r.size()));
  });
}

double detrended_range(const HeightProfile& p, double window_m) {
  return per_piece(p, window_m, [](const std::vector<double>& r) {
    const auto [lo, hi] = std::minmax_element(r.begin(), r.end());
    return *hi - *lo;
  });
}

double spectral_slope(const HeightProfile& p, double min_wavelength_m, double max_wavelength_m) {
  const double step = lattice_step(p);
  std::vector<double> z = resample(p, step);
  const std::size_t n = z.size();
  if (n < 16) return kNaN;
  std::vector<double> r = detrend(z.data(), n);
  // Hann taper against the leakage of the ends, which would flatten a steep spectrum.
  cv::Mat signal(1, static_cast<int>(n), CV_64F);
  for (std::size_t i = 0; i < n; ++i)
    signal.at<double>(0, static_cast<int>(i)) =
        r[i] * 0.5 * (1.0 - std::cos(2.0 * kPi * static_cast<double>(i) / static_cast<double>(n - 1)));
  cv::Mat spectrum;
  cv::dft(signal, spectrum, cv::DFT_COMPLEX_OUTPUT);
  const double length = step * static_cast<double>(n);
  const double k_lo = 1.0 / max_wavelength_m, k_hi = std::min(1.0 / min_wavelength_m, 0.5 / step);
  if (!(k_hi > 2.0 * k_lo)) return kNaN;
  // Ten bins a decade, equal in log wavenumber; a bin's power is its mean.
  const double bins_per_decade = 10.0;
  std::map<long, std::pair<double, int>> bins;
  for (std::size_t m = 1; m <= n / 2; ++m) {
    const double k = static_cast<double>(m) / length;
    if (k < k_lo || k > k_hi) continue;
    const cv::Vec2d c = spectrum.at<cv::Vec2d>(0, static_cast<int>(m));
    const long b = static_cast<long>(std::floor(std::log10(k) * bins_per_decade));
    auto& bin = bins[b];
    bin.first += c[0] * c[0] + c[1] * c[1];
    bin.second += 1;
  }
  if (bins.size() < 3) return kNaN;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& [b, bin] : bins) {
    const double x = (static_cast<double>(b) + 0.5) / bins_per_decade;
    const double y = std::log10(bin.first / bin.second);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double nb = static_cast<double>(bins.size());
  return (nb * sxy - sx * sy) / (nb * sxx - sx * sx);
}

ProfileFigures profile_figures(const HeightProfile& p) {
  check_profile(p);
  ProfileFigures f;
  f.chain_rugosity_2cm = chain_rugosity(p, 0.02);
  f.chain_rugosity_10cm = chain_rugosity(p, 0.10);
  f.chain_rugosity_50cm = chain_rugosity(p, 0.50);
  f.detrended_sd_05m = detrended_sd(p, 0.5);
  f.detrended_sd_1m = detrended_sd(p, 1.0);
  f.detrended_sd_5m = detrended_sd(p, 5.0);
  // A profile a little short of 20 m (the Palau lines are 18 to 20 m) is one piece.
  const double length = p.distance_m.back() - p.distance_m.front();
  f.relief_20m = detrended_range(p, length < 20.0 && length >= 15.0 ? length : 20.0);
  f.spectral_slope = spectral_slope(p);
  return f;
}

HeightProfile dem_row_profile(const io::Raster& dem, std::size_t row) {
  HeightProfile p;
  if (dem.bands.empty() || row >= dem.rows) throw Error("dem_row_profile: no such row");
  for (std::size_t c = 0; c < dem.cols; ++c) {
    const float z = dem.bands[0][row * dem.cols + c];
    if (std::isnan(z)) continue;
    p.distance_m.push_back(dem.x_of(c));
    p.height_m.push_back(z);
  }
  return p;
}

HeightProfile dem_column_profile(const io::Raster& dem, std::size_t column) {
  HeightProfile p;
  if (dem.bands.empty() || column >= dem.cols) throw Error("dem_column_profile: no such column");
  // South to north: the distance grows as the row number falls.
  for (std::size_t r = dem.rows; r-- > 0;) {
    const float z = dem.bands[0][r * dem.cols + column];
    if (std::isnan(z)) continue;
    p.distance_m.push_back(dem.y_of(r));
    p.height_m.push_back(z);
  }
  return p;
}

std::vector<HeightProfile> read_points_profiles(const std::string& path, const std::string& distance_column,
                                                const std::string& height_column) {
  const io::CsvTable t = io::CsvTable::read(path);
  const std::size_t dc = t.column(distance_column), hc = t.column(height_column);
  const auto line = t.find_column("LINE_ID");
  std::map<std::string, HeightProfile> lines;
  std::vector<std::string> order;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const std::string id = line ? std::string(t.field(r, *line)) : std::string();
    auto [it, fresh] = lines.try_emplace(id);
    if (fresh) order.push_back(id);
    HeightProfile& p = it->second;
    const double d = t.number(r, dc), z = t.number(r, hc);
    // Points exported from a GIS repeat a vertex now and then: keep the first.
    if (!p.distance_m.empty() && !(d > p.distance_m.back())) continue;
    p.distance_m.push_back(d);
    p.height_m.push_back(z);
  }
  std::vector<HeightProfile> out;
  for (const auto& id : order) out.push_back(std::move(lines[id]));
  return out;
}

std::vector<HeightProfile> read_depth_columns(const std::string& path, double spacing_m,
                                              std::vector<std::string>* names) {
  if (!(spacing_m > 0.0)) throw UsageError("a transect's sample spacing must be positive");
  const io::CsvTable t = io::CsvTable::read(path);
  std::vector<HeightProfile> out;
  // The first column numbers the samples.
  for (std::size_t c = 1; c < t.header().size(); ++c) {
    HeightProfile p;
    for (std::size_t r = 0; r < t.rows(); ++r) {
      const auto depth = t.optional_number(r, c);
      if (!depth) continue;
      p.distance_m.push_back(static_cast<double>(r) * spacing_m);
      p.height_m.push_back(-*depth);
    }
    if (p.distance_m.size() < 8) continue;
    out.push_back(std::move(p));
    if (names) names->push_back(t.header()[c]);
  }
  return out;
}

}  // namespace auvsurvey::terrain
