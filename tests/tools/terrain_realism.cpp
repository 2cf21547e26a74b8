// Does terrain-make's synthetic seafloor look like a real reef at every scale
// a sonar and a camera resolve? One table, real sites and synthetic classes
// side by side, of the figures terrain/realism.hpp defines: chain rugosity at
// 2, 10 and 50 cm, detrended height s.d. in 0.5, 1 and 5 m pieces, relief
// per 20 m, the slope of the height spectrum over 0.05-10 m, and the
// surface-area rugosity of 1 m windows where the data is 2-D. A row's figure
// is the median over the row's profiles (or windows).
//
//   terrain_realism [--shared DIR] [--real FILE] [--write-real FILE]
//                         [--seeds 1,2,3] [--check]
//
// Real rows: every site of DIR/reef-profiles (the four Palau SfM lines, the
// ten Kenting sites of five towed transects each) and DIR/reef-phr (the SfM
// DEM's lines along the strip, and its 1 m windows), or, where the data is
// absent, the figures recorded from them in FILE (--real; --write-real
// records them). Synthetic rows: for each kind and seed, 20 m transects drawn
// at random over a 50 x 75 m site and sampled every 7 mm (the Palau lines'
// spacing) from the analytic surface, sorted by the model's reef weight along
// them into reef (mean weight >= 0.7; the even kind is reef throughout) and
// sand (<= 0.02), and 1 m squares at 1 cm, sorted the same way, for the 1 m
// windows.
//
// --check: exit 1 unless every figure of every synthetic reef row lies in the
// real reef sites' range widened by 10 % (of R - 1 for a rugosity, of the
// value otherwise), and every sand figure at or below that of the smoothest
// real site, SuperSeagrass, widened the same way (that site is seagrass on
// sand, rougher than bare sand). Not a timing benchmark: the experiment that
// calibrates the synthetic model from real data (Makefile.data
// terrain-realism) and, on one seed, a test.
#include <auvsurvey/io/csv.hpp>
#include <auvsurvey/io/raster.hpp>
#include <auvsurvey/terrain/grid.hpp>
#include <auvsurvey/terrain/realism.hpp>
#include <auvsurvey/terrain/synthetic.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace auvsurvey;
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kFigures = 9;
const char* const kNames[kFigures] = {"chain_2cm", "chain_10cm", "chain_50cm", "sd_0.5m_m", "sd_1m_m",
                                      "sd_5m_m",   "relief_20m_m", "spectral_slope", "sa_rugosity_1m"};
// Rugosities are compared on R - 1; the rest on their value.
const bool kIsRugosity[kFigures] = {true, true, true, false, false, false, false, false, true};

struct Row {
  std::string site, kind;  // kind: "real reef", "real sand" (SuperSeagrass), "reef", "sand"
  std::size_t profiles = 0;
  double figure[kFigures];
  Row() { std::fill(figure, figure + kFigures, kNaN); }
};

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Row summarise_profiles(const std::string& site, const std::string& kind, const std::vector<terrain::HeightProfile>& ps,
                       const std::vector<float>& windows = {}) {
  Row row;
  row.site = site;
  row.kind = kind;
  row.profiles = ps.size();
  std::vector<double> v[kFigures];
  for (const auto& p : ps) {
    const terrain::ProfileFigures f = terrain::profile_figures(p);
    const double values[] = {f.chain_rugosity_2cm, f.chain_rugosity_10cm, f.chain_rugosity_50cm,
                             f.detrended_sd_05m,   f.detrended_sd_1m,     f.detrended_sd_5m,
                             f.relief_20m,         f.spectral_slope};
    for (int k = 0; k < kFigures - 1; ++k) v[k].push_back(values[k]);
  }
  for (float w : windows) v[kFigures - 1].push_back(w);
  for (int k = 0; k < kFigures; ++k) row.figure[k] = median(v[k]);
  return row;
}

// The reef-phr strip runs north-south: its lines are the DEM's columns, cut
// where the SfM model has holes longer than 0.5 m so no chain bridges a gap.
std::vector<terrain::HeightProfile> strip_lines(const io::Raster& dem) {
  std::vector<terrain::HeightProfile> out;
  for (std::size_t c = 0; c < dem.cols; c += 10) {
    const terrain::HeightProfile p = terrain::dem_column_profile(dem, c);
    terrain::HeightProfile piece;
    auto flush = [&] {
      if (piece.distance_m.size() >= 200 && piece.distance_m.back() - piece.distance_m.front() >= 5.0)
        out.push_back(piece);
      piece = {};
    };
    for (std::size_t i = 0; i < p.distance_m.size(); ++i) {
      if (!piece.distance_m.empty() && p.distance_m[i] - piece.distance_m.back() > 0.5) flush();
      piece.distance_m.push_back(p.distance_m[i]);
      piece.height_m.push_back(p.height_m[i]);
    }
    flush();
  }
  return out;
}

std::vector<Row> real_rows(const std::string& shared) {
  std::vector<Row> rows;
  const std::string profiles = shared + "/reef-profiles";
  std::vector<std::string> palau;
  for (const auto& e : fs::directory_iterator(profiles))
    if (e.path().filename().string().rfind("palau-", 0) == 0) palau.push_back(e.path().string());
  std::sort(palau.begin(), palau.end());
  for (const auto& path : palau) {
    std::string site = fs::path(path).stem().string();
    const std::string kind = site == "palau-SuperSeagrass" ? "real sand" : "real reef";
    rows.push_back(summarise_profiles(site, kind, terrain::read_points_profiles(path)));
  }
  // Kenting: 20 m transects of 159 depths, five a site (columns YEAR_SITE_Tn).
  std::vector<std::string> names;
  const auto transects = terrain::read_depth_columns(profiles + "/kenting-50-transects.csv", 20.0 / 159.0, &names);
  std::map<std::string, std::vector<terrain::HeightProfile>> by_site;
  for (std::size_t i = 0; i < transects.size(); ++i) {
    const std::string site = names[i].substr(0, names[i].rfind("_T"));
    by_site["kenting-" + site].push_back(transects[i]);
  }
  for (const auto& [site, ps] : by_site) rows.push_back(summarise_profiles(site, "real reef", ps));
  const io::Raster dem = io::read_raster(shared + "/reef-phr/PHR_080619PM_DEM_1cm.tif");
  const io::Raster sa = terrain::dem_rugosity(dem, 1.0);
  rows.push_back(summarise_profiles("reef-phr", "real reef", strip_lines(dem), sa.bands[0]));
  return rows;
}

void write_rows(const std::string& path, const std::vector<Row>& rows) {
  std::ofstream out(path);
  std::vector<std::string> header = {"site", "class", "profiles"};
  for (const char* n : kNames) header.push_back(n);
  io::CsvWriter w(out, header);
  for (const auto& r : rows) {
    w << r.site << r.kind << r.profiles;
    for (double f : r.figure) w << f;
    w.end_row();
  }
  if (!out.flush()) throw std::runtime_error("cannot write " + path);
}

std::vector<Row> read_rows(const std::string& path) {
  const io::CsvTable t = io::CsvTable::read(path);
  std::vector<Row> rows;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    Row row;
    row.site = t.field(r, t.column("site"));
    row.kind = t.field(r, t.column("class"));
    row.profiles = static_cast<std::size_t>(t.integer(r, t.column("profiles")));
    for (int k = 0; k < kFigures; ++k) row.figure[k] = t.optional_number(r, t.column(kNames[k])).value_or(kNaN);
    rows.push_back(row);
  }
  return rows;
}

// Synthetic transects and 2 x 2 m squares of one kind and seed, by class.
void synthetic_rows(terrain::SeafloorKind kind, std::uint64_t seed, std::vector<Row>& rows) {
  terrain::SyntheticOptions o;
  o.kind = kind;
  o.seed = seed;
  const terrain::SyntheticSurface surface(o);
  std::mt19937_64 rng(seed * 7919 + 17);
  std::uniform_real_distribution<double> ux(0.0, o.width_m), uy(0.0, o.length_m), ua(0.0, 2.0 * 3.14159265358979);
  const double length = 20.0, spacing = 0.007;
  const std::size_t wanted = 48;
  std::vector<terrain::HeightProfile> reef, sand;
  for (int tries = 0; tries < 8000 && (reef.size() < wanted || sand.size() < wanted); ++tries) {
    const double a = ua(rng), x0 = ux(rng), y0 = uy(rng);
    const double x1 = x0 + length * std::cos(a), y1 = y0 + length * std::sin(a);
    if (x1 < 0 || x1 > o.width_m || y1 < 0 || y1 > o.length_m) continue;
    terrain::HeightProfile p;
    double weight = 0.0;
    const std::size_t n = static_cast<std::size_t>(length / spacing) + 1;
    for (std::size_t i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) / static_cast<double>(n - 1);
      const double x = x0 + t * (x1 - x0), y = y0 + t * (y1 - y0);
      p.distance_m.push_back(t * length);
      p.height_m.push_back(surface.height(x, y));
      weight += surface.reef_weight(x, y);
    }
    weight /= static_cast<double>(n);
    if (weight >= 0.7 && reef.size() < wanted) reef.push_back(std::move(p));
    else if (weight <= 0.02 && sand.size() < wanted) sand.push_back(std::move(p));
  }
  // 1 m windows at 1 cm, classed by the window's mean weight.
  std::vector<float> reef_sa, sand_sa;
  const std::size_t windows = 120;
  for (int tries = 0; tries < 2000 && (reef_sa.size() < windows || sand_sa.size() < windows); ++tries) {
    const double x0 = ux(rng) * (o.width_m - 1.0) / o.width_m, y0 = uy(rng) * (o.length_m - 1.0) / o.length_m;
    io::Raster dem;
    dem.cols = dem.rows = 100;
    dem.dx = dem.dy = 0.01;
    dem.x_min = x0;
    dem.y_max = y0 + 1.0;
    double weight = 0.0;
    for (std::size_t r = 5; r < dem.rows; r += 10)
      for (std::size_t c = 5; c < dem.cols; c += 10) weight += surface.reef_weight(dem.x_of(c), dem.y_of(r)) / 100.0;
    std::vector<float>* into = weight >= 0.7 ? &reef_sa : weight <= 0.02 ? &sand_sa : nullptr;
    if (!into || into->size() >= windows) continue;
    dem.bands.assign(1, std::vector<float>(dem.cols * dem.rows));
    for (std::size_t r = 0; r < dem.rows; ++r)
      for (std::size_t c = 0; c < dem.cols; ++c)
        dem.bands[0][r * dem.cols + c] = static_cast<float>(surface.height(dem.x_of(c), dem.y_of(r)));
    const io::Raster sa = terrain::dem_rugosity(dem, 1.0);
    for (float v : sa.bands[0])
      if (std::isfinite(v)) into->push_back(v);
  }
  const std::string name = terrain::to_string(kind) + " seed " + std::to_string(seed);
  if (!reef.empty()) rows.push_back(summarise_profiles(name, "reef", reef, reef_sa));
  if (!sand.empty()) rows.push_back(summarise_profiles(name, "sand", sand, sand_sa));
}

std::string cell(double v, int k) {
  if (!std::isfinite(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, k == 7 ? "%.2f" : "%.3f", v);
  return buf;
}

// The interval [lo, hi] widened by 10 % of each end (of R - 1 for a rugosity).
std::pair<double, double> widened(double lo, double hi, int k) {
  const double base = kIsRugosity[k] ? 1.0 : 0.0;
  auto scale = [&](double v, double f) { return base + (v - base) * f; };
  // For the spectral slope (negative) the steeper end is the lower one.
  return (lo - base) >= 0 ? std::pair{scale(lo, 1 / 1.1), scale(hi, 1.1)} : std::pair{scale(lo, 1.1), scale(hi, 1 / 1.1)};
}

}  // namespace

int main(int argc, char** argv) {
  std::string shared = "../shared/data", real_file, write_real;
  std::vector<std::uint64_t> seeds = {1, 2, 3};
  bool check = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "terrain_realism: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--shared") shared = value();
    else if (a == "--real") real_file = value();
    else if (a == "--write-real") write_real = value();
    else if (a == "--check") check = true;
    else if (a == "--seeds") {
      seeds.clear();
      std::stringstream ss(value());
      for (std::string s; std::getline(ss, s, ',');) seeds.push_back(std::stoull(s));
    } else {
      std::fprintf(stderr, "usage: terrain_realism [--shared DIR] [--real FILE] [--write-real FILE] [--seeds S,..] [--check]\n");
      return 2;
    }
  }
  try {
    std::vector<Row> rows;
    if (fs::exists(shared + "/reef-profiles") && fs::exists(shared + "/reef-phr")) {
      rows = real_rows(shared);
      if (!write_real.empty()) write_rows(write_real, rows);
    } else if (!real_file.empty()) {
      rows = read_rows(real_file);
      std::printf("(real figures from %s: %s not found)\n", real_file.c_str(), shared.c_str());
    } else {
      std::fprintf(stderr, "terrain_realism: %s has no reef-profiles and no --real file was given\n",
                   shared.c_str());
      return 1;
    }
    const std::size_t real_count = rows.size();
    for (auto kind : {terrain::SeafloorKind::uneven, terrain::SeafloorKind::even})
      for (auto seed : seeds) synthetic_rows(kind, seed, rows);

    std::printf("| site | class | profiles |");
    for (const char* n : kNames) std::printf(" %s |", n);
    std::printf("\n|---|---|---|");
    for (int k = 0; k < kFigures; ++k) std::printf("---|");
    std::printf("\n");
    double lo[kFigures], hi[kFigures], sand_ref[kFigures];
    std::fill(lo, lo + kFigures, kNaN);
    std::fill(hi, hi + kFigures, kNaN);
    std::fill(sand_ref, sand_ref + kFigures, kNaN);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const Row& r = rows[i];
      std::printf("| %s | %s | %zu |", r.site.c_str(), r.kind.c_str(), r.profiles);
      for (int k = 0; k < kFigures; ++k) std::printf(" %s |", cell(r.figure[k], k).c_str());
      std::printf("\n");
      if (i >= real_count) continue;
      for (int k = 0; k < kFigures; ++k) {
        const double v = r.figure[k];
        if (!std::isfinite(v)) continue;
        if (r.kind == "real reef") {
          lo[k] = std::isfinite(lo[k]) ? std::min(lo[k], v) : v;
          hi[k] = std::isfinite(hi[k]) ? std::max(hi[k], v) : v;
        } else if (r.kind == "real sand") {
          sand_ref[k] = v;
        }
      }
    }
    std::printf("| real reef range, widened 10 %% | | |");
    for (int k = 0; k < kFigures; ++k) {
      const auto [a, b] = widened(lo[k], hi[k], k);
      std::printf(" %s to %s |", cell(a, k).c_str(), cell(b, k).c_str());
    }
    std::printf("\n");
    int failures = 0;
    for (std::size_t i = real_count; i < rows.size(); ++i) {
      const Row& r = rows[i];
      for (int k = 0; k < kFigures; ++k) {
        const double v = r.figure[k];
        if (!std::isfinite(v)) continue;
        if (r.kind == "reef") {
          const auto [a, b] = widened(lo[k], hi[k], k);
          if (std::isfinite(a) && (v < a || v > b)) {
            std::printf("outside: %s reef %s = %s, real reef %s to %s\n", r.site.c_str(), kNames[k],
                        cell(v, k).c_str(), cell(a, k).c_str(), cell(b, k).c_str());
            ++failures;
          }
        } else if (r.kind == "sand" && std::isfinite(sand_ref[k])) {
          const auto [a, b] = widened(sand_ref[k], sand_ref[k], k);
          // The spectral slope of bare sand is whatever ripples make it: it is not a roughness.
          if (k != 7 && v > b) {
            std::printf("rougher than SuperSeagrass: %s sand %s = %s, limit %s\n", r.site.c_str(), kNames[k],
                        cell(v, k).c_str(), cell(b, k).c_str());
            ++failures;
          } else if (k != 7) {
            std::printf("sand %s %s: %s, SuperSeagrass %s (%s)\n", r.site.c_str(), kNames[k], cell(v, k).c_str(),
                        cell(sand_ref[k], k).c_str(), v >= a ? "inside its range" : "below it");
          }
        }
      }
    }
    std::printf("%d synthetic figures outside their targets\n", failures);
    return check && failures > 0 ? 1 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "terrain_realism: %s\n", e.what());
    return 1;
  }
}
