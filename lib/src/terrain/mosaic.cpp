#include "auvsurvey/terrain/mosaic.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/core/parallel.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/terrain/grid.hpp"
#include "sampling.hpp"

namespace auvsurvey::terrain {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::size_t kMaxPlacements = 100000;
// All prepared tiles and pieces together: two floats a cell kept (512 MiB),
// and about 30 bytes a cell of the largest while it is prepared.
constexpr std::uint64_t kMaxPreparedCells = std::uint64_t{1} << 26;

double smooth01(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Uniform in [0, 1) from the generator's top 53 bits: the standard
// distributions differ between library implementations, this does not.
double unit(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

std::size_t cells_for(double extent, double cell) {
  return static_cast<std::size_t>(std::max(2.0, std::round(extent / cell)));
}

// Squared distance along one line of n samples `h` apart: d[p] = min over q
// of f[q] + ((p - q) h)^2, by the lower envelope of the parabolas rooted at
// the finite f[q] (Felzenszwalb and Huttenlocher's method). f is 0 outside
// the data and infinite inside.
void distance_line(const std::vector<double>& f, std::vector<double>& d, double h, std::vector<std::size_t>& v,
                   std::vector<double>& z) {
  const std::size_t n = f.size();
  v.resize(n);
  z.resize(n + 1);
  std::ptrdiff_t k = -1;
  for (std::size_t q = 0; q < n; ++q) {
    if (!std::isfinite(f[q])) continue;
    const double fq = f[q] + (q * h) * (q * h);
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -kInf;
      z[1] = kInf;
      continue;
    }
    double s;
    for (;;) {
      const std::size_t r = v[static_cast<std::size_t>(k)];
      s = (fq - (f[r] + (r * h) * (r * h))) / (2.0 * h * static_cast<double>(q - r));
      if (s <= z[static_cast<std::size_t>(k)]) --k;  // z[0] is -inf, so k stays >= 0
      else break;
    }
    ++k;
    v[static_cast<std::size_t>(k)] = q;
    z[static_cast<std::size_t>(k)] = s;
    z[static_cast<std::size_t>(k) + 1] = kInf;
  }
  d.assign(n, kInf);
  if (k < 0) return;
  std::size_t j = 0;
  for (std::size_t p = 0; p < n; ++p) {
    const double x = static_cast<double>(p) * h;
    while (z[j + 1] < x) ++j;
    const double e = (static_cast<double>(p) - static_cast<double>(v[j])) * h;
    d[p] = f[v[j]] + e * e;
  }
}

// Euclidean distance in metres from each cell centre of `inside` to the
// nearest centre outside it, the frame beyond the grid counting as outside.
std::vector<double> distance_to_outside(const std::vector<std::uint8_t>& inside, std::size_t cols, std::size_t rows,
                                        double dx, double dy) {
  const std::size_t pc = cols + 2, pr = rows + 2;
  std::vector<double> g(pc * pr, 0.0);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c)
      if (inside[r * cols + c]) g[(r + 1) * pc + c + 1] = kInf;
  // Columns, then rows; each line on its own, so any thread count gives the same bits.
  parallel_for(pc, [&](std::size_t c) {
    std::vector<double> f(pr), d;
    std::vector<std::size_t> v;
    std::vector<double> z;
    for (std::size_t r = 0; r < pr; ++r) f[r] = g[r * pc + c];
    distance_line(f, d, dy, v, z);
    for (std::size_t r = 0; r < pr; ++r) g[r * pc + c] = d[r];
  });
  parallel_for(pr, [&](std::size_t r) {
    std::vector<double> f(g.begin() + static_cast<std::ptrdiff_t>(r * pc),
                          g.begin() + static_cast<std::ptrdiff_t>((r + 1) * pc)),
        d;
    std::vector<std::size_t> v;
    std::vector<double> z;
    distance_line(f, d, dx, v, z);
    std::copy(d.begin(), d.end(), g.begin() + static_cast<std::ptrdiff_t>(r * pc));
  });
  std::vector<double> out(cols * rows);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) out[r * cols + c] = std::sqrt(g[(r + 1) * pc + c + 1]);
  return out;
}

// One tile (or piece of a tile) made ready to place: its weight and its
// weighted levelled relief on its own cells, in a frame centred on its data.
struct Prepared {
  std::size_t cols = 0, rows = 0;
  double dx = 1, dy = 1;
  double cu = 0, cv = 0;  // centre of the data from the window's north-west corner (u east, v north)
  std::vector<float> w, wh;
  // Blocks of the data for placement: centres relative to the data's centre,
  // each covering a square of half-side `half_u` x `half_v` of the weight's support.
  std::vector<Eigen::Vector2d> blocks;
  double half_u = 0, half_v = 0;
  std::size_t valid = 0, filled = 0;
  double tilt_deg = 0, relief_m = 0, max_weight = 0;
};

struct Source {
  io::Raster raster;  // band 0 only, heights z up, NaN where no data
  std::string name;
  std::vector<std::uint32_t> valid_sum;  // summed-area table of valid cells, (cols + 1) x (rows + 1)
};

Source read_source(const std::string& path, bool negate) {
  Source s;
  s.name = display_name(path);
  s.raster = io::read_raster(path);
  if (io::crs_is_geographic(s.raster.crs_wkt))
    throw Error(s.name, "the tile is in a geographic CRS (degrees, not metres); reproject it first, e.g. gdalwarp -t_srs " +
                            io::utm_crs_for(s.raster));
  s.raster.bands.resize(1);
  s.raster.band_names = {"height_m"};
  for (float& z : s.raster.bands[0]) {
    if (!std::isfinite(z)) {
      z = std::numeric_limits<float>::quiet_NaN();
      continue;
    }
    if (negate) z = -z;
    if (!(std::abs(z) <= 1e7)) throw Error(s.name, "a height of " + human_number(z) + " m is beyond 10,000 km");
  }
  const std::size_t cols = s.raster.cols, rows = s.raster.rows;
  s.valid_sum.assign((cols + 1) * (rows + 1), 0);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) {
      const std::size_t i = (r + 1) * (cols + 1) + c + 1;
      s.valid_sum[i] = (std::isnan(s.raster.bands[0][r * cols + c]) ? 0u : 1u) + s.valid_sum[i - 1] +
                       s.valid_sum[i - cols - 1] - s.valid_sum[i - cols - 2];
    }
  if (s.valid_sum.back() == 0) throw Error(s.name, "the tile has no valid cell (all no data)");
  return s;
}

std::size_t valid_in(const Source& s, std::size_t c0, std::size_t r0, std::size_t cols, std::size_t rows) {
  const std::size_t w = s.raster.cols + 1;
  const auto& t = s.valid_sum;
  return t[(r0 + rows) * w + c0 + cols] + t[r0 * w + c0] - t[r0 * w + c0 + cols] - t[(r0 + rows) * w + c0];
}

Prepared prepare(const Source& src, std::size_t c0, std::size_t r0, std::size_t cols, std::size_t rows,
                 const MosaicOptions& o, double occupancy_cell) {
  const io::Raster& in = src.raster;
  Prepared p;
  p.cols = cols;
  p.rows = rows;
  p.dx = in.dx;
  p.dy = in.dy;
  const std::size_t n = cols * rows;
  std::vector<double> z(n);
  std::vector<std::uint8_t> valid(n);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) {
      const float v = in.bands[0][(r + r0) * in.cols + c + c0];
      z[r * cols + c] = v;
      valid[r * cols + c] = !std::isnan(v);
    }

  // Levelling: the least-squares plane of the valid cells, in coordinates
  // about the window's centre so that the normal equations stay well conditioned.
  const double mu = 0.5 * static_cast<double>(cols) * p.dx, mv = -0.5 * static_cast<double>(rows) * p.dy;
  auto u_of = [&](std::size_t c) { return (static_cast<double>(c) + 0.5) * p.dx; };
  auto v_of = [&](std::size_t r) { return -(static_cast<double>(r) + 0.5) * p.dy; };
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) {
      if (!valid[r * cols + c]) continue;
      const Eigen::Vector3d q(u_of(c) - mu, v_of(r) - mv, 1.0);
      ata += q * q.transpose();
      atb += q * z[r * cols + c];
      ++p.valid;
    }
  Eigen::FullPivLU<Eigen::Matrix3d> lu(ata);
  if (p.valid < 3 || lu.rank() < 3)
    throw Error(src.name, "the tile has " + std::to_string(p.valid) +
                              " valid cells, too few off one line to fit the plane it is levelled by");
  const Eigen::Vector3d plane = lu.solve(atb);
  p.tilt_deg = std::atan(std::hypot(plane[0], plane[1])) * 180.0 / kPi;
  std::vector<float> levelled_valid;
  levelled_valid.reserve(p.valid);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) {
      double& h = z[r * cols + c];
      if (!valid[r * cols + c]) continue;
      h -= plane[0] * (u_of(c) - mu) + plane[1] * (v_of(r) - mv) + plane[2];
      levelled_valid.push_back(static_cast<float>(h));
    }
  const Summary levels = summarise(levelled_valid);
  p.relief_m = levels.p95 - levels.p05;

  // Holes: no-data areas that do not reach the window's edge (4-connected)
  // and are no larger than fill_holes_m2 are filled from their rim inwards,
  // each ring from the mean of its already known 8-neighbours. Larger holes
  // and no data reaching the edge are outside the tile: sand.
  std::vector<std::uint8_t> inside = valid;  // the tile's data once holes are filled
  {
    std::vector<int> label(n, 0);  // 0 unvisited no data, -1 reaches the edge, >0 an enclosed hole
    std::vector<std::size_t> stack;
    auto flood = [&](std::size_t seed, int id, std::vector<std::size_t>* members) {
      bool edge = false;
      stack.assign(1, seed);
      label[seed] = id;
      while (!stack.empty()) {
        const std::size_t i = stack.back();
        stack.pop_back();
        if (members) members->push_back(i);
        const std::size_t r = i / cols, c = i % cols;
        if (r == 0 || c == 0 || r + 1 == rows || c + 1 == cols) edge = true;
        auto visit = [&](std::size_t j) {
          if (!valid[j] && label[j] == 0) {
            label[j] = id;
            stack.push_back(j);
          }
        };
        if (c > 0) visit(i - 1);
        if (c + 1 < cols) visit(i + 1);
        if (r > 0) visit(i - cols);
        if (r + 1 < rows) visit(i + cols);
      }
      return edge;
    };
    const double cell_area = p.dx * p.dy;
    int next = 1;
    std::vector<std::size_t> members;
    for (std::size_t i = 0; i < n; ++i) {
      if (valid[i] || label[i] != 0) continue;
      members.clear();
      const int id = next++;
      const bool edge = flood(i, id, &members);
      if (edge || static_cast<double>(members.size()) * cell_area > o.fill_holes_m2) continue;
      // Fill this hole ring by ring; a ring reads only cells known before it.
      std::vector<std::uint8_t> known(members.size(), 0);
      std::size_t left = members.size();
      std::vector<std::pair<std::size_t, double>> ring;
      while (left > 0) {
        ring.clear();
        for (std::size_t m = 0; m < members.size(); ++m) {
          if (known[m]) continue;
          const std::size_t j = members[m], r = j / cols, c = j % cols;
          double sum = 0;
          int count = 0;
          for (int dr = -1; dr <= 1; ++dr)
            for (int dc = -1; dc <= 1; ++dc) {
              if (dr == 0 && dc == 0) continue;
              const std::size_t rr = r + static_cast<std::size_t>(dr), cc = c + static_cast<std::size_t>(dc);
              if (rr >= rows || cc >= cols) continue;  // wraps below zero too
              const std::size_t k = rr * cols + cc;
              if (inside[k]) {
                sum += z[k];
                ++count;
              }
            }
          if (count > 0) ring.emplace_back(m, sum / count);
        }
        for (const auto& [m, value] : ring) {
          z[members[m]] = value;
          inside[members[m]] = 1;
          known[m] = 1;
        }
        left -= ring.size();
        p.filled += ring.size();
        if (ring.empty()) break;  // cannot happen for an enclosed hole; no endless loop if it did
      }
    }
  }

  // Feathering: the weight rises with the distance from the data's edge
  // (half a cell at a cell next to no data) to 1 at feather_m.
  const std::vector<double> dist = distance_to_outside(inside, cols, rows, p.dx, p.dy);
  const double half_cell = 0.5 * std::min(p.dx, p.dy);
  p.w.assign(n, 0.0f);
  p.wh.assign(n, 0.0f);
  std::size_t c_lo = cols, c_hi = 0, r_lo = rows, r_hi = 0;
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) {
      const std::size_t i = r * cols + c;
      if (!inside[i]) continue;
      const double edge = std::max(0.0, dist[i] - half_cell);
      const double w = o.feather_m > 0.0 ? smooth01(edge / o.feather_m) : 1.0;
      p.w[i] = static_cast<float>(w);
      p.wh[i] = static_cast<float>(w * z[i]);
      p.max_weight = std::max(p.max_weight, w);
      c_lo = std::min(c_lo, c);
      c_hi = std::max(c_hi, c);
      r_lo = std::min(r_lo, r);
      r_hi = std::max(r_hi, r);
    }
  p.cu = 0.5 * static_cast<double>(c_lo + c_hi + 1) * p.dx;
  p.cv = -0.5 * static_cast<double>(r_lo + r_hi + 1) * p.dy;

  // Blocks of about the occupancy cell; the weight reaches one cell beyond
  // its last cell centre (bilinear interpolation to the zero outside).
  const std::size_t b = std::max<std::size_t>(1, static_cast<std::size_t>(occupancy_cell / std::max(p.dx, p.dy)));
  p.half_u = 0.5 * static_cast<double>(b + 1) * p.dx;
  p.half_v = 0.5 * static_cast<double>(b + 1) * p.dy;
  for (std::size_t br = 0; br < rows; br += b)
    for (std::size_t bc = 0; bc < cols; bc += b) {
      bool any = false;
      for (std::size_t r = br; r < std::min(rows, br + b) && !any; ++r)
        for (std::size_t c = bc; c < std::min(cols, bc + b) && !any; ++c) any = inside[r * cols + c];
      if (!any) continue;
      // The block's centre as if it were whole: its square then covers every cell's support.
      const double u = (static_cast<double>(bc) + 0.5 * static_cast<double>(b)) * p.dx - p.cu;
      const double v = -(static_cast<double>(br) + 0.5 * static_cast<double>(b)) * p.dy - p.cv;
      p.blocks.emplace_back(u, v);
    }
  return p;
}

// A placement on the site.
struct Placed {
  std::shared_ptr<const Prepared> tile;
  double x = 0, y = 0, cos_a = 1, sin_a = 0, flip = 1;
  double plane_a = 0, plane_b = 0, plane_c = 0;  // the sand under it: z = a (x - x0) + b (y - y0) + c
  double lo_x = 0, lo_y = 0, hi_x = 0, hi_y = 0;  // bounding box of its weight's support

  // Bilinear weight and weighted relief at site (px, py); false outside its box.
  bool sample(double px, double py, double& w, double& wh) const {
    if (px < lo_x || px > hi_x || py < lo_y || py > hi_y) return false;
    const double qx = cos_a * (px - x) + sin_a * (py - y), qy = -sin_a * (px - x) + cos_a * (py - y);
    const Prepared& t = *tile;
    const double fc = (flip * qx + t.cu) / t.dx - 0.5, fr = -(qy + t.cv) / t.dy - 0.5;
    const double c0 = std::floor(fc), r0 = std::floor(fr);
    if (c0 < -1.0 || r0 < -1.0 || c0 >= static_cast<double>(t.cols) || r0 >= static_cast<double>(t.rows)) return false;
    const double tc = fc - c0, tr = fr - r0;
    const std::ptrdiff_t ci = static_cast<std::ptrdiff_t>(c0), ri = static_cast<std::ptrdiff_t>(r0);
    const std::ptrdiff_t cols = static_cast<std::ptrdiff_t>(t.cols), rows = static_cast<std::ptrdiff_t>(t.rows);
    w = wh = 0.0;
    for (int k = 0; k < 4; ++k) {
      const std::ptrdiff_t c = ci + (k & 1), r = ri + (k >> 1);
      if (c < 0 || r < 0 || c >= cols || r >= rows) continue;
      const double f = ((k & 1) ? tc : 1.0 - tc) * ((k >> 1) ? tr : 1.0 - tr);
      const std::size_t i = static_cast<std::size_t>(r * cols + c);
      w += f * t.w[i];
      wh += f * t.wh[i];
    }
    return w > 0.0;
  }
  // Site position of a point of the tile's frame (about its data's centre).
  Eigen::Vector2d to_site(const Eigen::Vector2d& q) const {
    const double u = flip * q.x();
    return {x + cos_a * u - sin_a * q.y(), y + sin_a * u + cos_a * q.y()};
  }
};

// The site's surface: sand, and the placements found through buckets of a
// few metres.
class MosaicSurface {
 public:
  MosaicSurface(const SyntheticOptions& site, std::vector<Placed> placed)
      : sand_(site), flat_(site.kind == SeafloorKind::flat), placed_(std::move(placed)) {
    x0_ = site.x_min;
    y0_ = site.y_min;
    cell_ = std::max(2.0, std::sqrt(site.width_m * site.length_m / 1e6));
    cols_ = static_cast<std::size_t>(std::ceil(site.width_m / cell_)) + 1;
    rows_ = static_cast<std::size_t>(std::ceil(site.length_m / cell_)) + 1;
    buckets_.resize(cols_ * rows_);
    for (std::size_t i = 0; i < placed_.size(); ++i) {
      const Placed& p = placed_[i];
      const std::size_t c0 = bucket(p.lo_x, x0_, cols_), c1 = bucket(p.hi_x, x0_, cols_);
      const std::size_t r0 = bucket(p.lo_y, y0_, rows_), r1 = bucket(p.hi_y, y0_, rows_);
      for (std::size_t r = r0; r <= r1; ++r)
        for (std::size_t c = c0; c <= c1; ++c) buckets_[r * cols_ + c].push_back(static_cast<std::uint32_t>(i));
    }
  }
  const SyntheticSurface& sand() const { return sand_; }

  // Height and reef weight at (x, y).
  void sample(double x, double y, double& z, double& weight) const {
    const double s = flat_ ? 0.0 : sand_.sand_height(x, y);
    double w_sum = 0.0, z_sum = 0.0;
    for (std::uint32_t i : buckets_[bucket(y, y0_, rows_) * cols_ + bucket(x, x0_, cols_)]) {
      const Placed& p = placed_[i];
      double w, wh;
      if (!p.sample(x, y, w, wh)) continue;
      w_sum += w;
      z_sum += w * (p.plane_a * (x - p.x) + p.plane_b * (y - p.y) + p.plane_c) + wh;
    }
    z = (1.0 - w_sum) * s + z_sum;
    weight = w_sum;
  }
  double weight(double x, double y) const {
    double w_sum = 0.0;
    for (std::uint32_t i : buckets_[bucket(y, y0_, rows_) * cols_ + bucket(x, x0_, cols_)]) {
      double w, wh;
      if (placed_[i].sample(x, y, w, wh)) w_sum += w;
    }
    return w_sum;
  }

 private:
  std::size_t bucket(double v, double origin, std::size_t n) const {
    const double b = std::floor((v - origin) / cell_);
    return static_cast<std::size_t>(std::clamp(b, 0.0, static_cast<double>(n - 1)));
  }
  SyntheticSurface sand_;
  bool flat_;
  std::vector<Placed> placed_;
  double x0_ = 0, y0_ = 0, cell_ = 1;
  std::size_t cols_ = 1, rows_ = 1;
  std::vector<std::vector<std::uint32_t>> buckets_;
};

// Which cells of a grid over the site the placed tiles' data occupy.
class Occupancy {
 public:
  explicit Occupancy(const SyntheticOptions& site) : site_(site) {
    cell_ = std::max({0.05, site.resolution_m, std::sqrt(site.width_m * site.length_m / 1e7)});
    cols_ = static_cast<std::size_t>(std::ceil(site.width_m / cell_));
    rows_ = static_cast<std::size_t>(std::ceil(site.length_m / cell_));
    taken_.assign(cols_ * rows_, 0);
  }
  double cell() const { return cell_; }
  // Marks (or, without `mark`, tests) every cell a block's square touches.
  bool free(const Placed& p, bool mark) {
    const Prepared& t = *p.tile;
    const double ex = std::abs(p.cos_a) * t.half_u + std::abs(p.sin_a) * t.half_v;
    const double ey = std::abs(p.sin_a) * t.half_u + std::abs(p.cos_a) * t.half_v;
    for (const auto& b : t.blocks) {
      const Eigen::Vector2d q = p.to_site(b);
      const std::size_t c0 = index(q.x() - ex, site_.x_min, cols_), c1 = index(q.x() + ex, site_.x_min, cols_);
      const std::size_t r0 = index(q.y() - ey, site_.y_min, rows_), r1 = index(q.y() + ey, site_.y_min, rows_);
      for (std::size_t r = r0; r <= r1; ++r)
        for (std::size_t c = c0; c <= c1; ++c) {
          std::uint8_t& cell = taken_[r * cols_ + c];
          if (mark) cell = 1;
          else if (cell) return false;
        }
    }
    return true;
  }

 private:
  std::size_t index(double v, double origin, std::size_t n) const {
    const double i = std::floor((v - origin) / cell_);
    return static_cast<std::size_t>(std::clamp(i, 0.0, static_cast<double>(n - 1)));
  }
  const SyntheticOptions& site_;
  double cell_ = 0.05;
  std::size_t cols_ = 0, rows_ = 0;
  std::vector<std::uint8_t> taken_;
};

// Sets the turn and the mirror of a placement.
void orient(Placed& p, double angle_deg, bool mirror) {
  const double a = angle_deg * kPi / 180.0;
  p.cos_a = std::cos(a);
  p.sin_a = std::sin(a);
  p.flip = mirror ? -1.0 : 1.0;
}

// The extent of a placement's support relative to its (x, y).
void support_extent(const Placed& p, double& lo_x, double& lo_y, double& hi_x, double& hi_y) {
  const Prepared& t = *p.tile;
  const double ex = std::abs(p.cos_a) * t.half_u + std::abs(p.sin_a) * t.half_v;
  const double ey = std::abs(p.sin_a) * t.half_u + std::abs(p.cos_a) * t.half_v;
  lo_x = lo_y = kInf;
  hi_x = hi_y = -kInf;
  for (const auto& b : t.blocks) {
    const double u = p.flip * b.x();
    const double qx = p.cos_a * u - p.sin_a * b.y(), qy = p.sin_a * u + p.cos_a * b.y();
    lo_x = std::min(lo_x, qx - ex);
    hi_x = std::max(hi_x, qx + ex);
    lo_y = std::min(lo_y, qy - ey);
    hi_y = std::max(hi_y, qy + ey);
  }
}

double normalise_angle(double deg) {
  double a = std::fmod(deg, 360.0);
  if (a < 0) a += 360.0;
  return a == 360.0 ? 0.0 : a;
}

}  // namespace

TilePlacement parse_placement(const std::string& text) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(text);
  while (std::getline(in, field, ',')) fields.push_back(field);
  if (!text.empty() && text.back() == ',') fields.push_back("");
  const std::string what = "--place '" + text + "': ";
  if (fields.size() < 2 || fields.size() > 4) throw UsageError(what + "give X,Y[,ANGLE_DEG[,MIRROR]]");
  std::vector<double> v;
  for (const auto& f : fields) {
    const auto number = io::parse_double(f);
    if (!number || !std::isfinite(*number)) throw UsageError(what + "'" + f + "' is not a finite number");
    v.push_back(*number);
  }
  TilePlacement p;
  p.x = v[0];
  p.y = v[1];
  if (v.size() >= 3) {
    if (std::abs(v[2]) > 1e6) throw UsageError(what + "the angle is beyond 1e6 degrees");
    p.angle_deg = v[2];
    p.mirror = false;
  }
  if (v.size() == 4) {
    if (v[3] != 0.0 && v[3] != 1.0) throw UsageError(what + "MIRROR is 0 or 1");
    p.mirror = v[3] == 1.0;
  }
  return p;
}

void MosaicOptions::validate() const {
  site.validate();
  if (tiles.empty()) throw UsageError("a mosaic needs at least one tile");
  if (!(feather_m >= 0.0) || !(feather_m <= 1000.0))
    throw UsageError("feather must be a number of metres from 0 to 1000");
  if (!(fill_holes_m2 >= 0.0) || !std::isfinite(fill_holes_m2))
    throw UsageError("the hole area to fill must be a finite number of square metres, 0 or more");
  if (piece_m)
    for (double v : *piece_m)
      if (!(v > 0.0) || !(v <= 1e5)) throw UsageError("a piece's sides must be positive numbers of metres");
  if (count > kMaxPlacements) throw UsageError("at most " + std::to_string(kMaxPlacements) + " tiles can be placed");
  if (count != 0 && count < places.size())
    throw UsageError(std::to_string(places.size()) + " places are given for " + std::to_string(count) + " tiles");
  if (places.size() > kMaxPlacements) throw UsageError("at most " + std::to_string(kMaxPlacements) + " places");
  if (max_tries == 0) throw UsageError("the placement needs at least one try");
  for (const auto& p : places) {
    if (!(p.x >= site.x_min && p.x <= site.x_min + site.width_m && p.y >= site.y_min &&
          p.y <= site.y_min + site.length_m))
      throw UsageError("a place at (" + human_number(p.x) + ", " + human_number(p.y) + ") is outside the site, " +
                       human_number(site.x_min) + " to " + human_number(site.x_min + site.width_m) + " by " +
                       human_number(site.y_min) + " to " + human_number(site.y_min + site.length_m));
    if (p.angle_deg && !std::isfinite(*p.angle_deg)) throw UsageError("a place's angle must be finite");
  }
}

Terrain make_mosaic_terrain(const MosaicOptions& o, MosaicReport* report, const ProgressFn& progress) {
  o.validate();
  MosaicReport rep;
  std::vector<Source> sources;
  sources.reserve(o.tiles.size());
  for (const auto& path : o.tiles) sources.push_back(read_source(path, o.depth_positive_down));
  const std::size_t count = o.count != 0 ? o.count : std::max(o.tiles.size(), o.places.size());

  Occupancy occupancy(o.site);
  const SyntheticSurface sand(o.site);
  const bool flat = o.site.kind == SeafloorKind::flat;
  const double site_x1 = o.site.x_min + o.site.width_m, site_y1 = o.site.y_min + o.site.length_m;
  // The placements' own stream, apart from the sand's.
  std::mt19937_64 rng(o.site.seed ^ 0x6d6f7361696373ULL);
  std::vector<std::shared_ptr<const Prepared>> whole(o.tiles.size());
  std::uint64_t prepared_cells = 0;
  std::vector<Placed> placed;
  placed.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    report_progress(progress, "placing tiles", i, count);
    const std::size_t ti = i % o.tiles.size();
    const Source& src = sources[ti];
    PlacedTile info;
    info.tile = ti;
    std::shared_ptr<const Prepared> tile;
    if (o.piece_m) {
      const double pc = std::round((*o.piece_m)[0] / src.raster.dx), pr = std::round((*o.piece_m)[1] / src.raster.dy);
      const std::string piece = human_number((*o.piece_m)[0]) + " x " + human_number((*o.piece_m)[1]) + " m";
      if (pc < 2.0 || pr < 2.0) throw Error(src.name, "a piece of " + piece + " is under 2 of the tile's cells a side");
      if (pc > static_cast<double>(src.raster.cols) || pr > static_cast<double>(src.raster.rows))
        throw Error(src.name, "the tile, " + human_number(static_cast<double>(src.raster.cols) * src.raster.dx) +
                                  " x " + human_number(static_cast<double>(src.raster.rows) * src.raster.dy) +
                                  " m, is smaller than a piece of " + piece);
      info.cols = static_cast<std::size_t>(pc);
      info.rows = static_cast<std::size_t>(pr);
      bool found = false;
      for (std::size_t t = 0; t < o.max_tries && !found; ++t) {
        info.col0 = static_cast<std::size_t>(unit(rng) * static_cast<double>(src.raster.cols - info.cols + 1));
        info.row0 = static_cast<std::size_t>(unit(rng) * static_cast<double>(src.raster.rows - info.rows + 1));
        found = 2 * valid_in(src, info.col0, info.row0, info.cols, info.rows) >= info.cols * info.rows;
      }
      if (!found)
        throw Error(src.name, "no piece of " + piece + " with half its cells valid was found in " +
                                  std::to_string(o.max_tries) + " tries; use smaller pieces");
      prepared_cells += static_cast<std::uint64_t>(info.cols) * info.rows;
      if (prepared_cells > kMaxPreparedCells)
        throw UsageError("the pieces hold more than " + std::to_string(kMaxPreparedCells) +
                         " cells in all; use fewer or smaller pieces");
      tile = std::make_shared<const Prepared>(prepare(src, info.col0, info.row0, info.cols, info.rows, o, occupancy.cell()));
    } else {
      if (!whole[ti]) {
        prepared_cells += static_cast<std::uint64_t>(src.raster.cols) * src.raster.rows;
        if (prepared_cells > kMaxPreparedCells)
          throw Error(src.name, "the tiles hold more than " + std::to_string(kMaxPreparedCells) + " cells in all");
        whole[ti] = std::make_shared<const Prepared>(
            prepare(src, 0, 0, src.raster.cols, src.raster.rows, o, occupancy.cell()));
      }
      tile = whole[ti];
      info.cols = src.raster.cols;
      info.rows = src.raster.rows;
    }
    Placed p;
    p.tile = tile;
    const std::string which = "placement " + std::to_string(i + 1) + " of " + std::to_string(count);
    double lo_x, lo_y, hi_x, hi_y;
    if (i < o.places.size()) {
      const TilePlacement& g = o.places[i];
      info.given = true;
      const bool draw = !g.angle_deg;
      info.angle_deg = draw ? unit(rng) * 360.0 : normalise_angle(*g.angle_deg);
      info.mirror = g.mirror ? *g.mirror : (draw && unit(rng) < 0.5);
      orient(p, info.angle_deg, info.mirror);
      p.x = info.x = g.x;
      p.y = info.y = g.y;
      support_extent(p, lo_x, lo_y, hi_x, hi_y);
      if (p.x + lo_x < o.site.x_min || p.x + hi_x > site_x1 || p.y + lo_y < o.site.y_min || p.y + hi_y > site_y1)
        throw Error(src.name, which + ", placed at (" + human_number(g.x) + ", " + human_number(g.y) +
                                  "), reaches beyond the site's edge");
      if (!occupancy.free(p, false))
        throw Error(src.name, which + ", placed at (" + human_number(g.x) + ", " + human_number(g.y) +
                                  "), overlaps a tile placed before it");
    } else {
      bool fits = false, inside_site = false;
      for (std::size_t t = 0; t < o.max_tries && !fits; ++t) {
        info.tries = t + 1;
        info.angle_deg = unit(rng) * 360.0;
        info.mirror = unit(rng) < 0.5;
        orient(p, info.angle_deg, info.mirror);
        support_extent(p, lo_x, lo_y, hi_x, hi_y);
        const double ux = unit(rng), uy = unit(rng);
        const double x0 = o.site.x_min - lo_x, x1 = site_x1 - hi_x, y0 = o.site.y_min - lo_y, y1 = site_y1 - hi_y;
        if (!(x1 >= x0) || !(y1 >= y0)) continue;  // this turn does not fit the site at all
        inside_site = true;
        p.x = x0 + ux * (x1 - x0);
        p.y = y0 + uy * (y1 - y0);
        fits = occupancy.free(p, false);
      }
      if (!inside_site)
        throw Error(src.name, which + ", " + human_number(static_cast<double>(tile->cols) * tile->dx) + " x " +
                                  human_number(static_cast<double>(tile->rows) * tile->dy) + " m, fits inside the site at none of " +
                                  std::to_string(o.max_tries) + " turns tried; give a larger --size or smaller pieces");
      if (!fits)
        throw Error(src.name, which + " found no place inside the site clear of the others in " +
                                  std::to_string(o.max_tries) + " tries; place fewer tiles or give a larger --size");
      info.x = p.x;
      info.y = p.y;
    }
    occupancy.free(p, true);
    p.lo_x = p.x + lo_x;
    p.hi_x = p.x + hi_x;
    p.lo_y = p.y + lo_y;
    p.hi_y = p.y + hi_y;
    // The sand's plane under the tile's data, so the reef follows the swell
    // but not the ripples.
    if (!flat) {
      Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
      Eigen::Vector3d atb = Eigen::Vector3d::Zero();
      for (const auto& b : tile->blocks) {
        const Eigen::Vector2d q = p.to_site(b);
        const Eigen::Vector3d a(q.x() - p.x, q.y() - p.y, 1.0);
        ata += a * a.transpose();
        atb += a * sand.sand_height(q.x(), q.y());
      }
      const Eigen::FullPivLU<Eigen::Matrix3d> lu(ata);
      if (lu.rank() == 3) {
        const Eigen::Vector3d plane = lu.solve(atb);
        p.plane_a = plane[0];
        p.plane_b = plane[1];
        p.plane_c = plane[2];
      } else {
        p.plane_c = sand.sand_height(p.x, p.y);  // data along one line of blocks
      }
    }
    info.valid_cells = tile->valid;
    info.filled_cells = tile->filled;
    info.tilt_deg = tile->tilt_deg;
    info.relief_m = tile->relief_m;
    info.max_weight = tile->max_weight;
    rep.placed.push_back(info);
    placed.push_back(std::move(p));
  }
  report_progress(progress, "placing tiles", count, count);
  const MosaicSurface surface(o.site, std::move(placed));

  Terrain t;
  detail::sample_dem(
      t, o.site.x_min, o.site.y_min, o.site.width_m, o.site.length_m, cells_for(o.site.width_m, o.site.resolution_m),
      cells_for(o.site.length_m, o.site.resolution_m),
      [&](double x, double y, double& z, double& weight) { surface.sample(x, y, z, weight); }, progress);
  const io::Raster& dem = t.dem;
  const auto& w = t.reef.bands[0];
  std::size_t reef = 0, core = 0;
  for (float v : w) {
    reef += v > 0.0f;
    core += v >= 1.0f - 1e-6f;
  }
  rep.reef_fraction = static_cast<double>(reef) / static_cast<double>(w.size());
  rep.core_fraction = static_cast<double>(core) / static_cast<double>(w.size());

  // Mesh and texture: the same surface at their own resolutions; the
  // texture is the synthetic palette, coral where the tiles' weight says reef.
  t.mesh = detail::sample_mesh(
      dem, cells_for(o.site.width_m, o.site.mesh_resolution_m), cells_for(o.site.length_m, o.site.mesh_resolution_m),
      [&](double x, double y) {
        double z, weight;
        surface.sample(x, y, z, weight);
        return z;
      },
      progress);
  t.texture = detail::sample_texture(
      dem, cells_for(o.site.width_m, o.site.texture_resolution_m), cells_for(o.site.length_m, o.site.texture_resolution_m),
      [&](double x, double y) { return surface.sand().albedo(x, y, std::min(1.0, surface.weight(x, y))); }, progress);
  if (report) *report = std::move(rep);
  return t;
}

void write_placements_csv(const std::string& path, const MosaicOptions& o, const MosaicReport& report) {
  std::ostringstream text;
  io::CsvWriter csv(text, {"tile", "x_m", "y_m", "angle_deg", "mirror", "given", "col0", "row0", "cols", "rows",
                           "valid_cells", "filled_cells", "tilt_deg", "relief_m", "max_weight", "tries"});
  for (const auto& p : report.placed) {
    csv << o.tiles[p.tile] << p.x << p.y << p.angle_deg << (p.mirror ? 1 : 0) << (p.given ? 1 : 0) << p.col0
        << p.row0 << p.cols << p.rows << p.valid_cells << p.filled_cells << p.tilt_deg << p.relief_m
        << p.max_weight << p.tries;
    csv.end_row();
  }
  io::write_file_atomically(path, text.str());
}

}  // namespace auvsurvey::terrain
