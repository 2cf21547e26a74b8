#include "auvsurvey/terrain/import.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/quantity_error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/geodetic.hpp"
#include "auvsurvey/io/mesh.hpp"
#include "auvsurvey/io/raster.hpp"
#include "auvsurvey/terrain/grid.hpp"
#include "auvsurvey/terrain/synthetic.hpp"
#include "auvsurvey/terrain/banded.hpp"
#include "noise.hpp"
#include "png_rows.hpp"
#include "sampling.hpp"

namespace auvsurvey::terrain {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

bool looks_like_mesh(const std::string& path) {
  const std::string ext = io::extension(path);
  if (ext == "ply" || ext == "obj" || ext == "off") return true;
  if (path == "-") return false;
  // By content: a PLY or OFF file whatever its name.
  char bytes[4] = {0, 0, 0, 0};
  std::ifstream in(path, std::ios::binary);
  if (!in.read(bytes, 4)) return false;  // the raster reader reports the problem
  const std::string head(bytes, 4);
  return head == "ply\n" || head == "ply\r" || head.compare(0, 3, "OFF") == 0 || head == "COFF";
}

std::size_t count_valid(const io::Raster& dem) {
  std::size_t n = 0;
  for (float z : dem.bands[0]) n += std::isnan(z) ? 0 : 1;
  return n;
}

double median_height(const io::Raster& dem) {
  std::vector<float> v;
  for (float z : dem.bands[0])
    if (!std::isnan(z)) v.push_back(z);
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The cells of `dem` whose centres lie inside the box: the grid (no bands),
// and its first column and row in the DEM.
io::Raster crop_grid(const io::Raster& dem, const std::array<double, 4>& box, std::size_t& col0, std::size_t& row0) {
  auto first = [](double lo, double origin, double cell) { return std::ceil((lo - origin) / cell - 0.5); };
  auto last = [](double hi, double origin, double cell) { return std::floor((hi - origin) / cell - 0.5); };
  const double c0 = std::max(0.0, first(box[0], dem.x_min, dem.dx));
  const double c1 = std::min(static_cast<double>(dem.cols) - 1, last(box[2], dem.x_min, dem.dx));
  const double r0 = std::max(0.0, first(-box[3], -dem.y_max, dem.dy));
  const double r1 = std::min(static_cast<double>(dem.rows) - 1, last(-box[1], -dem.y_max, dem.dy));
  if (!(c1 >= c0) || !(r1 >= r0)) throw QuantityError("crop", " box holds no cell of the DEM");
  io::Raster out;
  out.cols = static_cast<std::size_t>(c1 - c0) + 1;
  out.rows = static_cast<std::size_t>(r1 - r0) + 1;
  out.dx = dem.dx;
  out.dy = dem.dy;
  out.x_min = dem.x_min + c0 * dem.dx;
  out.y_max = dem.y_max - r0 * dem.dy;
  out.crs_wkt = dem.crs_wkt;
  out.band_names = {"height_m"};
  col0 = static_cast<std::size_t>(c0);
  row0 = static_cast<std::size_t>(r0);
  return out;
}

io::Raster crop_dem(const io::Raster& dem, const std::array<double, 4>& box) {
  std::size_t c0 = 0, r0 = 0;
  io::Raster out = crop_grid(dem, box, c0, r0);
  out.bands.assign(1, std::vector<float>(out.cols * out.rows));
  for (std::size_t r = 0; r < out.rows; ++r)
    for (std::size_t c = 0; c < out.cols; ++c) out.bands[0][r * out.cols + c] = dem.bands[0][(r + r0) * dem.cols + c + c0];
  return out;
}

io::TriangleMesh crop_mesh(const io::TriangleMesh& mesh, const std::array<double, 4>& box) {
  auto inside = [&](const Eigen::Vector3d& v) {
    return v.x() >= box[0] && v.x() <= box[2] && v.y() >= box[1] && v.y() <= box[3];
  };
  io::TriangleMesh out;
  std::vector<int> remap(mesh.vertices.size(), -1);
  for (const auto& f : mesh.faces) {
    if (!inside(mesh.vertices[f[0]]) || !inside(mesh.vertices[f[1]]) || !inside(mesh.vertices[f[2]])) continue;
    Eigen::Vector3i g;
    for (int k = 0; k < 3; ++k) {
      int& m = remap[f[k]];
      if (m < 0) {
        m = static_cast<int>(out.vertices.size());
        out.vertices.push_back(mesh.vertices[f[k]]);
        if (!mesh.colors.empty()) out.colors.push_back(mesh.colors[f[k]]);
      }
      g[k] = m;
    }
    out.faces.push_back(g);
  }
  if (out.faces.empty()) throw QuantityError("crop", " box holds no triangle of the mesh");
  return out;
}

double median_edge_xy(const io::TriangleMesh& mesh) {
  std::vector<double> e;
  e.reserve(mesh.faces.size() * 3);
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k) {
      const double d = (mesh.vertices[f[k]] - mesh.vertices[f[(k + 1) % 3]]).head<2>().norm();
      if (d > 0) e.push_back(d);
    }
  if (e.empty()) return 0.0;
  std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2), e.end());
  return e[e.size() / 2];
}

// The sizes follow from the data's extent: too many cells is bad data (exit 1).
void check_cells(std::uint64_t n, std::uint64_t limit, const char* what) {
  if (n > limit)
    throw Error(std::string(what) + ": " + std::to_string(n) + " cells exceed the limit of " + std::to_string(limit));
}

// The faces mesh_from_dem makes of the cells between a row of heights and
// the next one south (cols heights each): two where all four corners are
// valid, one where three are.
std::uint64_t row_faces(const float* north, const float* south, std::size_t cols) {
  std::uint64_t n = 0;
  for (std::size_t c = 0; c + 1 < cols; ++c) {
    const int present =
        !std::isnan(north[c]) + !std::isnan(north[c + 1]) + !std::isnan(south[c]) + !std::isnan(south[c + 1]);
    n += present == 4 ? 2 : present == 3 ? 1 : 0;
  }
  return n;
}

// A DEM's mesh needs a face: every DEM import's one Error.
void check_dem_faces(std::uint64_t faces, const std::string& name) {
  if (faces == 0) throw Error(name, "the DEM has no two adjacent valid cells to make a surface of");
}

// Heights beyond 10,000 km and positions beyond 1e9 m are no seafloor: they
// come from corrupt data, and the ray caster and the map cannot hold them.
void check_reach(double x, double y, double z, const std::string& name) {
  if (!(std::abs(x) <= 1e9 && std::abs(y) <= 1e9))
    throw Error(name, "a position of (" + human_number(x) + ", " + human_number(y) + ") m is beyond 1e9 m");
  if (!(std::abs(z) <= 1e7)) throw Error(name, "a height of " + human_number(z) + " m is beyond 10,000 km");
}

// The DEM branch of import_terrain, from the raster read (and cropped) on:
// reprojection, heights, the mesh. import_truth_surface shares it, so a DEM
// scored as ground truth is the surface terrain-make would have made of it.
void import_dem(io::Raster raster, const ImportOptions& o, ImportReport& rep, const std::string& name, Terrain& t) {
  const bool geographic = io::crs_is_geographic(raster.crs_wkt);
  if (geographic && o.refuse_geographic && o.target_crs.empty())
    throw Error(name, "the DEM is in a geographic CRS (degrees, not metres); reproject it to metres, e.g. "
                      "leave out --no-reproject, or run gdalwarp -t_srs " + io::utm_crs_for(raster) + " first");
  if (geographic || !o.target_crs.empty()) {
    if (raster.crs_wkt.empty())
      throw UsageError(name + ": the DEM has no CRS to reproject from; leave out --to-crs");
    rep.reprojected_to = o.target_crs.empty() ? io::utm_crs_for(raster) : o.target_crs;
    rep.reprojected_from_geographic = geographic;
    try {
      raster = io::reproject_raster(raster, rep.reprojected_to);
    } catch (const UsageError&) {
      throw;
    } catch (const Error& e) {
      throw Error(name, e.message());
    }
  }
  t.dem.cols = raster.cols;
  t.dem.rows = raster.rows;
  t.dem.x_min = raster.x_min;
  t.dem.y_max = raster.y_max;
  t.dem.dx = raster.dx;
  t.dem.dy = raster.dy;
  t.dem.crs_wkt = raster.crs_wkt;
  t.dem.band_names = {"height_m"};
  t.dem.bands = {std::move(raster.bands[0])};  // a DEM is the first band
  if (o.resolution_m != 0.0) throw QuantityError("resolution", " applies to synthetic terrain and meshes; a DEM keeps its cells");
  check_reach(t.dem.x_min, t.dem.y_max, 0.0, name);
  for (float z : t.dem.bands[0])
    if (std::isfinite(z)) check_reach(0.0, 0.0, z, name);
  if (o.depth_positive_down)
    for (float& z : t.dem.bands[0]) z = -z;
  if (count_valid(t.dem) == 0) throw Error(name, "the DEM has no valid cell (all no data)");
  if (o.mesh_resolution_m == 0.0 || std::abs(o.mesh_resolution_m - t.dem.dx) < 1e-9 * t.dem.dx) {
    t.mesh = mesh_from_dem(t.dem);
  } else {
    // A mesh grid of its own spacing, heights interpolated from the DEM.
    io::Raster grid;
    const double width = t.x_max() - t.x_min(), length = t.y_max() - t.y_min();
    grid.cols = static_cast<std::size_t>(std::max(2.0, std::round(width / o.mesh_resolution_m)));
    grid.rows = static_cast<std::size_t>(std::max(2.0, std::round(length / o.mesh_resolution_m)));
    check_cells(static_cast<std::uint64_t>(grid.cols) * grid.rows, kMaxMeshVertices, "mesh");
    grid.dx = width / static_cast<double>(grid.cols);
    grid.dy = length / static_cast<double>(grid.rows);
    grid.x_min = t.x_min();
    grid.y_max = t.y_max();
    grid.bands.assign(1, std::vector<float>(grid.cols * grid.rows));
    std::vector<double> z(grid.cols * grid.rows);
    for (std::size_t r = 0; r < grid.rows; ++r)
      for (std::size_t c = 0; c < grid.cols; ++c) {
        z[r * grid.cols + c] = t.height_at(grid.x_of(c), grid.y_of(r));
        grid.bands[0][r * grid.cols + c] = static_cast<float>(z[r * grid.cols + c]);
      }
    t.mesh = mesh_from_dem(grid);
    // Vertices in grid order, skipping no data: restore the double heights.
    std::size_t v = 0;
    for (double zz : z)
      if (!std::isnan(zz)) t.mesh.vertices[v++].z() = zz;
  }
  check_dem_faces(t.mesh.faces.size(), name);
}

}  // namespace

namespace {

// How coral-like DEM cell (r, c) looks: its steepness, from central
// differences; at(row, col) gives heights.
template <class At>
float slope_weight(const io::Raster& dem, std::size_t r, std::size_t c, const At& at) {
  const std::size_t cl = c > 0 ? c - 1 : c, cr = c + 1 < dem.cols ? c + 1 : c;
  const std::size_t ru = r > 0 ? r - 1 : r, rd = r + 1 < dem.rows ? r + 1 : r;
  const double gx = (cr > cl) ? (at(r, cr) - at(r, cl)) / (static_cast<double>(cr - cl) * dem.dx) : 0.0;
  const double gy = (rd > ru) ? (at(ru, c) - at(rd, c)) / (static_cast<double>(rd - ru) * dem.dy) : 0.0;
  const double slope = std::hypot(gx, gy);
  return std::isfinite(slope) ? static_cast<float>(detail::smoothstep(0.15, 0.8, slope)) : 0.0f;
}

// The generated texture's size over the DEM's extent, checked.
void texture_size(const io::Raster& dem, double resolution_m, std::size_t& width, std::size_t& height) {
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m)) throw UsageError("texture resolution must be positive");
  Terrain view;
  view.dem = dem;
  const double w = view.x_max() - view.x_min(), l = view.y_max() - view.y_min();
  width = static_cast<std::size_t>(std::max(1.0, std::round(w / resolution_m)));
  height = static_cast<std::size_t>(std::max(1.0, std::round(l / resolution_m)));
  check_cells(static_cast<std::uint64_t>(width) * height, kMaxTexturePixels, "texture");
}

// The synthetic palette the generated texture is coloured with.
SyntheticSurface texture_colours(std::uint64_t seed) {
  SyntheticOptions colour_options;
  colour_options.kind = SeafloorKind::even;
  colour_options.seed = seed;
  return SyntheticSurface(colour_options);
}

// Row r of the generated texture over the grid of `dem` (bands not read):
// at(row, col) gives a cell's height, weight(row, col) its slope_weight.
template <class At, class Weight>
void generated_texture_row(const io::Raster& dem, std::size_t width, std::size_t height, std::size_t r,
                 const SyntheticSurface& colours, const At& at, const Weight& weight, std::uint8_t* out) {
  const double x_max = dem.x_min + static_cast<double>(dem.cols) * dem.dx;
  const double y_min = dem.y_max - static_cast<double>(dem.rows) * dem.dy;
  const double px = (x_max - dem.x_min) / static_cast<double>(width), py = (dem.y_max - y_min) / static_cast<double>(height);
  const double y = dem.y_max - (static_cast<double>(r) + 0.5) * py;
  for (std::size_t c = 0; c < width; ++c) {
    const double x = dem.x_min + (static_cast<double>(c) + 0.5) * px;
    Eigen::Vector3d a = Eigen::Vector3d::Constant(0.2);
    if (!std::isnan(detail::bilinear_height(dem, x, y, at))) {
      const std::size_t dc = std::min(dem.cols - 1, static_cast<std::size_t>((x - dem.x_min) / dem.dx));
      const std::size_t dr = std::min(dem.rows - 1, static_cast<std::size_t>((dem.y_max - y) / dem.dy));
      a = colours.albedo(x, y, weight(dr, dc));
    }
    for (int k = 0; k < 3; ++k) out[3 * c + k] = static_cast<std::uint8_t>(std::lround(a[k] * 255.0));
  }
}

}  // namespace

Texture make_texture(const io::Raster& dem, double resolution_m, std::uint64_t seed, const ProgressFn& progress) {
  Texture tex;
  texture_size(dem, resolution_m, tex.width, tex.height);
  tex.rgb.resize(tex.width * tex.height * 3);
  const auto& h = dem.bands[0];
  const auto at = [&](std::size_t r, std::size_t c) { return h[r * dem.cols + c]; };
  // Steepness per DEM cell sets how coral-like a place looks.
  std::vector<float> weight(dem.cols * dem.rows, 0.0f);
  for (std::size_t r = 0; r < dem.rows; ++r)
    for (std::size_t c = 0; c < dem.cols; ++c) weight[r * dem.cols + c] = slope_weight(dem, r, c, at);
  const SyntheticSurface colours = texture_colours(seed);
  for_each_row(
      tex.height,
      [&](std::size_t r) {
        generated_texture_row(dem, tex.width, tex.height, r, colours, at,
                    [&](std::size_t dr, std::size_t dc) { return weight[dr * dem.cols + dc]; },
                    tex.rgb.data() + r * tex.width * 3);
      },
      progress, "texture");
  return tex;
}

namespace {

void check_import_options(const ImportOptions& o) {
  for (double v : {o.resolution_m, o.mesh_resolution_m, o.texture_resolution_m})
    if (!(v >= 0.0) || !std::isfinite(v)) throw UsageError("resolutions must be positive numbers");
  if (o.crop) {
    const auto& b = *o.crop;
    for (double v : b)
      if (!std::isfinite(v)) throw QuantityError("crop", " must be four finite numbers");
    if (!(b[2] > b[0]) || !(b[3] > b[1])) throw QuantityError("crop", " needs xmin < xmax and ymin < ymax");
  }
}

}  // namespace

Terrain import_terrain(const std::string& path, const ImportOptions& o, ImportReport* report,
                       const ProgressFn& progress) {
  check_import_options(o);
  ImportReport rep;
  rep.negated = o.depth_positive_down;
  Terrain t;
  const std::string name = display_name(path);
  if (looks_like_mesh(path)) {
    rep.from_mesh = true;
    t.mesh = io::read_mesh(path);
    if (t.mesh.faces.empty()) throw Error(name, "mesh has no faces");
    for (const auto& v : t.mesh.vertices) check_reach(v.x(), v.y(), v.z(), name);
    // Winding seen from above depends on x and y only, so faces that faced up
    // still do once depths become heights.
    if (o.depth_positive_down)
      for (auto& v : t.mesh.vertices) v.z() = -v.z();
    if (o.crop) t.mesh = crop_mesh(t.mesh, *o.crop);
    Eigen::Vector3d lo, hi;
    io::bounding_box(t.mesh, lo, hi);
    double cell = o.resolution_m;
    if (cell == 0.0) {
      // The mesh's own detail: its median edge, rounded down to a millimetre.
      cell = std::max(0.001, std::floor(median_edge_xy(t.mesh) * 1000.0) / 1000.0);
    }
    double x0 = lo.x(), y1 = hi.y(), x1 = hi.x(), y0 = lo.y();
    if (o.crop) {
      x0 = (*o.crop)[0];
      y0 = (*o.crop)[1];
      x1 = (*o.crop)[2];
      y1 = (*o.crop)[3];
    }
    const double cols = std::ceil((x1 - x0) / cell), rows = std::ceil((y1 - y0) / cell);
    if (!(cols >= 1.0) || !(rows >= 1.0) || cols * rows > static_cast<double>(kMaxDemCells))
      throw Error(name, "a DEM of " + human_number(cols) + " x " + human_number(rows) +
                            " cells for the mesh is empty or larger than the limit; choose another --resolution");
    // The texture's size follows from the same extent: check it before the
    // DEM is rasterised, not after (a far vertex made a 2.5 GB DEM first).
    const double tex_res = o.texture_resolution_m > 0.0 ? o.texture_resolution_m : std::min(cell, 0.01);
    const double tex_pixels = std::max(1.0, std::round((x1 - x0) / tex_res)) * std::max(1.0, std::round((y1 - y0) / tex_res));
    if (!(tex_pixels <= static_cast<double>(kMaxTexturePixels)))
      throw Error(name, "a texture of " + human_number(tex_pixels) + " pixels for the mesh's extent is larger than the limit of " +
                            std::to_string(kMaxTexturePixels) + "; choose another --texture-resolution");
    report_progress(progress, "rasterising", 0, 1);
    t.dem = rasterise_top_surface(t.mesh, x0, y1, cell, static_cast<std::size_t>(cols), static_cast<std::size_t>(rows));
    report_progress(progress, "rasterising", 1, 1);
  } else {
    io::Raster raster = io::read_raster(path);
    if (o.crop) raster = crop_dem(raster, *o.crop);  // in the input's coordinates, before any reprojection
    import_dem(std::move(raster), o, rep, name, t);
  }
  rep.valid_cells = count_valid(t.dem);
  if (rep.valid_cells == 0) throw Error(name, "no cell of the DEM has a surface");

  if (o.recentre) {
    rep.offset = Eigen::Vector3d(0.5 * (t.x_min() + t.x_max()), 0.5 * (t.y_min() + t.y_max()), median_height(t.dem));
    t.dem.x_min -= rep.offset.x();
    t.dem.y_max -= rep.offset.y();
    for (float& z : t.dem.bands[0]) z = static_cast<float>(z - rep.offset.z());
    for (auto& v : t.mesh.vertices) v -= rep.offset;
    t.dem.crs_wkt.clear();  // local coordinates are in no reference system
  }
  double tex_res = o.texture_resolution_m;
  if (tex_res == 0.0) tex_res = std::min(t.dem.dx, 0.01);
  t.texture = make_texture(t.dem, tex_res, o.seed, progress);
  if (report) *report = rep;
  return t;
}

namespace {

// Whether a truth DEM in `crs_wkt` is in degrees (to reproject); an Error
// for a projected one in another CRS than the map's.
bool truth_in_degrees(const std::string& crs_wkt, const std::string& frame_crs, const std::string& name) {
  if (io::crs_is_geographic(crs_wkt)) return true;
  const std::string dem_crs = io::compact_crs(crs_wkt);
  if (!dem_crs.empty() && !frame_crs.empty() && !io::same_crs(crs_wkt, frame_crs)) {
    // A projected DEM is not resampled behind the user's back: the truth
    // would no longer be the file they named.
    throw Error(name, "the DEM is in " + dem_crs.substr(0, 80) + ", the map in " + io::compact_crs(frame_crs).substr(0, 80) +
                          "; reproject the DEM first (gdalwarp -t_srs " + io::compact_crs(frame_crs).substr(0, 80) + ")");
  }
  return false;
}

}  // namespace

TruthSurface import_truth_surface(const std::string& path, const std::string& frame_crs) {
  const std::string name = display_name(path);
  TruthSurface truth;
  // Standard input is read as a mesh, as before DEMs were taken: its content
  // cannot be looked at twice.
  if (path == "-" || looks_like_mesh(path)) {
    truth.mesh = io::read_mesh(path);
    return truth;  // a mesh has no CRS of its own
  }
  io::Raster raster = io::read_raster(path);
  ImportOptions o;
  // As terrain-make does, into metres: the map's CRS where it has one.
  if (truth_in_degrees(raster.crs_wkt, frame_crs, name) && io::crs_is_projected(frame_crs)) o.target_crs = frame_crs;
  ImportReport rep;
  Terrain t;
  import_dem(std::move(raster), o, rep, name, t);
  truth.from_dem = true;
  truth.crs = io::compact_crs(t.dem.crs_wkt);
  truth.reprojected_to = rep.reprojected_to;
  truth.mesh = std::move(t.mesh);
  return truth;
}


namespace {

// The DEM's rows as import_dem makes them, read a row at a time: cropped,
// depths negated.
class DemRows {
 public:
  DemRows(const std::string& path, const ImportOptions& o) : reader_(path) {
    header_ = reader_.header();
    header_.band_names = {"height_m"};
    if (o.crop) header_ = crop_grid(reader_.header(), *o.crop, col0_, row0_);
    negate_ = o.depth_positive_down;
    row_.resize(reader_.header().cols);
  }
  const io::Raster& header() const { return header_; }
  const io::Raster& file() const { return reader_.header(); }
  void read(std::size_t r, float* out) {
    reader_.read_rows(row0_ + r, 1, row_.data());
    std::copy_n(row_.data() + col0_, header_.cols, out);
    if (negate_)
      for (std::size_t c = 0; c < header_.cols; ++c) out[c] = -out[c];
  }

 private:
  io::RasterRowReader reader_;
  io::Raster header_;
  std::size_t col0_ = 0, row0_ = 0;
  bool negate_ = false;
  std::vector<float> row_;
};

// DEM rows [first, first + rows.size()) of a DemRows read in order, kept
// while a band of texture rows needs them.
class RowWindow {
 public:
  explicit RowWindow(DemRows& dem) : dem_(dem) {}
  // Holds rows lo to hi (inclusive) afterwards; lo never decreases.
  void hold(std::size_t lo, std::size_t hi) {
    while (first_ < lo && !rows_.empty()) {
      rows_.erase(rows_.begin());
      ++first_;
    }
    if (rows_.empty()) first_ = std::max(first_, lo);
    while (first_ + rows_.size() <= hi) {
      std::vector<float> row(dem_.header().cols);
      dem_.read(first_ + rows_.size(), row.data());
      rows_.push_back(std::move(row));
    }
  }
  float at(std::size_t r, std::size_t c) const { return rows_[r - first_][c]; }

 private:
  DemRows& dem_;
  std::size_t first_ = 0;
  std::vector<std::vector<float>> rows_;
};

}  // namespace

std::optional<BandedTerrain> import_dem_in_bands(const std::string& path, const std::string& stem,
                                                 const ImportOptions& o, const BandedOptions& banded,
                                                 ImportReport* report, const ProgressFn& progress) {
  check_import_options(o);
  if (path == "-" || looks_like_mesh(path) || o.recentre) return std::nullopt;
  DemRows rows(path, o);
  const io::Raster& dem = rows.header();
  const std::string name = display_name(path);
  if (io::crs_is_geographic(rows.file().crs_wkt) || !o.target_crs.empty()) return std::nullopt;
  if (o.resolution_m != 0.0) throw QuantityError("resolution", " applies to synthetic terrain and meshes; a DEM keeps its cells");
  if (!(o.mesh_resolution_m == 0.0 || std::abs(o.mesh_resolution_m - dem.dx) < 1e-9 * dem.dx)) return std::nullopt;
  check_reach(dem.x_min, dem.y_max, 0.0, name);
  double tex_res = o.texture_resolution_m;
  if (tex_res == 0.0) tex_res = std::min(dem.dx, 0.01);
  BandedTerrain result;
  result.dem = dem;
  texture_size(dem, tex_res, result.texture_width, result.texture_height);

  // A first pass counts what the mesh holds: each row's valid cells (a
  // vertex's index is the count before it) and the triangles.
  const std::size_t cols = dem.cols;
  std::vector<std::uint64_t> first_vertex(dem.rows + 1, 0);
  std::vector<float> above(cols), below(cols);
  for (std::size_t r = 0; r < dem.rows; ++r) {
    rows.read(r, below.data());
    std::uint64_t valid = 0;
    for (float z : below)
      if (std::isfinite(z)) {
        check_reach(0.0, 0.0, z, name);
        ++valid;
      }
    first_vertex[r + 1] = first_vertex[r] + valid;
    if (r > 0) result.mesh_faces += row_faces(above.data(), below.data(), cols);
    std::swap(above, below);
    report_progress(progress, "counting", r + 1, dem.rows);
  }
  result.mesh_vertices = first_vertex[dem.rows];
  if (result.mesh_vertices == 0) throw Error(name, "the DEM has no valid cell (all no data)");
  check_dem_faces(result.mesh_faces, name);
  if (result.mesh_vertices > kMaxStreamedMeshVertices)
    throw Error(name, "its " + std::to_string(result.mesh_vertices) + " valid cells exceed the mesh's limit of " +
                          std::to_string(kMaxStreamedMeshVertices) +
                          " vertices (a PLY face's 32-bit index); --crop it or import it coarser");
  if (report) {
    *report = ImportReport{};
    report->negated = o.depth_positive_down;
    report->valid_cells = result.mesh_vertices;
  }
  detail::check_disk(stem + ".ply", 300 + 24 * result.mesh_vertices + 13 * result.mesh_faces);

  // The DEM, the rugosity windows and the mesh's vertices, a band of rows at
  // a time (a band holds the next row too, for the windows' last quads).
  std::optional<BandedWindows> windows = detail::banded_windows(dem, banded.window_m, false);
  const std::size_t k = windows ? windows->window_rows() : 1;
  const std::size_t band = detail::band_rows_for(banded.band_rows, cols, k, dem.rows);
  {
    DemRows again(path, o);
    io::GeoTiffRowWriter dem_out(stem + ".tif", dem);
    io::PlyStreamWriter ply(stem + ".ply", result.mesh_vertices, result.mesh_faces);
    std::vector<float> h((band + 1) * cols);
    std::size_t have = 0;
    for (std::size_t row0 = 0; row0 < dem.rows; row0 += band) {
      const std::size_t n = std::min(band, dem.rows - row0), made = std::min(n + 1, dem.rows - row0);
      for (std::size_t i = have; i < made; ++i) again.read(row0 + i, h.data() + i * cols);
      dem_out.write_rows(n, {h.data()});
      if (windows) windows->add_band(row0, n, h.data(), nullptr);
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t c = 0; c < cols; ++c) {
          const float z = h[i * cols + c];
          if (!std::isnan(z)) ply.add_vertex(dem.x_of(c), dem.y_of(row0 + i), static_cast<double>(z));
        }
      have = made - n;
      if (have) std::copy_n(h.data() + n * cols, cols, h.data());
      report_progress(progress, "DEM", row0 + n, dem.rows);
    }
    dem_out.commit();
    // The faces mesh_from_dem makes, two rows at a time.
    DemRows third(path, o);
    std::vector<std::int64_t> north_index(cols), south_index(cols);
    auto index_row = [&](std::size_t r, const std::vector<float>& z, std::vector<std::int64_t>& index) {
      std::int64_t next = static_cast<std::int64_t>(first_vertex[r]);
      for (std::size_t c = 0; c < cols; ++c) index[c] = std::isnan(z[c]) ? -1 : next++;
    };
    third.read(0, above.data());
    index_row(0, above, north_index);
    for (std::size_t r = 0; r + 1 < dem.rows; ++r) {
      third.read(r + 1, below.data());
      index_row(r + 1, below, south_index);
      for (std::size_t c = 0; c + 1 < cols; ++c) {
        // Row r is north of row r + 1: nw, ne above sw, se.
        const std::int64_t nw = north_index[c], ne = north_index[c + 1], sw = south_index[c], se = south_index[c + 1];
        const int present = (nw >= 0) + (ne >= 0) + (sw >= 0) + (se >= 0);
        if (present == 4) {
          ply.add_face(sw, se, ne);
          ply.add_face(sw, ne, nw);
        } else if (present == 3) {
          if (nw < 0) ply.add_face(sw, se, ne);
          else if (ne < 0) ply.add_face(sw, se, nw);
          else if (sw < 0) ply.add_face(se, ne, nw);
          else ply.add_face(sw, ne, nw);
        }
      }
      std::swap(above, below);
      std::swap(north_index, south_index);
      report_progress(progress, "mesh", r + 2, dem.rows);
    }
    ply.commit();
  }
  if (windows) result.rugosity = std::move(windows->rugosity);

  // The generated texture, a band of rows at a time over the DEM rows it
  // reaches: a pixel's height and the slope of its cell reach one row past.
  {
    DemRows fourth(path, o);
    RowWindow window(fourth);
    const std::size_t width = result.texture_width, height = result.texture_height;
    const SyntheticSurface colours = texture_colours(o.seed);
    detail::PngRowWriter png(stem + ".png", width, height);
    const std::size_t tex_band = detail::band_rows_for(banded.band_rows, width, 1, height);
    std::vector<std::uint8_t> rgb(tex_band * width * 3);
    const double y_min = dem.y_max - static_cast<double>(dem.rows) * dem.dy;
    const double py = (dem.y_max - y_min) / static_cast<double>(height);
    // The northern row of the cells a texture row's heights interpolate
    // (bilinear_height's r0): its cell's row (for the slope) is r0 or r0 + 1,
    // and the slope reaches one row further each way.
    auto dem_row = [&](std::size_t r) {
      const double y = dem.y_max - (static_cast<double>(r) + 0.5) * py;
      return static_cast<std::size_t>(std::clamp((dem.y_max - y) / dem.dy - 0.5, 0.0, static_cast<double>(dem.rows - 1)));
    };
    for (std::size_t row0 = 0; row0 < height; row0 += tex_band) {
      const std::size_t n = std::min(tex_band, height - row0);
      const std::size_t lo = dem_row(row0), hi = std::min(dem.rows - 1, dem_row(row0 + n - 1) + 2);
      window.hold(lo > 0 ? lo - 1 : 0, hi);
      const auto at = [&](std::size_t r, std::size_t c) { return window.at(r, c); };
      for_each_row(
          n,
          [&](std::size_t i) {
            generated_texture_row(dem, width, height, row0 + i, colours, at,
                                  [&](std::size_t dr, std::size_t dc) { return slope_weight(dem, dr, dc, at); },
                                  rgb.data() + i * width * 3);
          },
          {}, "texture");
      for (std::size_t i = 0; i < n; ++i) png.write_row(rgb.data() + i * width * 3);
      report_progress(progress, "texture", row0 + n, height);
    }
    png.commit();
  }
  return result;
}

struct DemTruth::State {
  std::optional<io::RasterRowReader> reader;
  io::Raster grid;
  std::string name;
  std::size_t vertices = 0;
  std::size_t c_lo = 0, c_hi = 0, r_lo = 0, r_hi = 0;
  double z_lo = std::numeric_limits<double>::infinity(), z_hi = -std::numeric_limits<double>::infinity();
  std::vector<float> heights;
};

DemTruth::DemTruth() : state_(std::make_unique<State>()) {}
DemTruth::~DemTruth() = default;
const io::Raster& DemTruth::grid() const { return state_->grid; }
const std::string& DemTruth::name() const { return state_->name; }
std::size_t DemTruth::vertices() const { return state_->vertices; }
double DemTruth::x_lo() const { return state_->grid.x_of(state_->c_lo); }
double DemTruth::x_hi() const { return state_->grid.x_of(state_->c_hi); }
double DemTruth::y_lo() const { return state_->grid.y_of(state_->r_hi); }
double DemTruth::y_hi() const { return state_->grid.y_of(state_->r_lo); }
double DemTruth::z_lo() const { return state_->z_lo; }
double DemTruth::z_hi() const { return state_->z_hi; }

std::unique_ptr<DemTruth> DemTruth::open(const std::string& path, const std::string& frame_crs) {
  if (path == "-" || looks_like_mesh(path)) return nullptr;
  std::unique_ptr<DemTruth> t(new DemTruth());
  State& s = *t->state_;
  s.name = display_name(path);
  s.reader.emplace(path);
  const io::Raster& file = s.reader->header();
  if (truth_in_degrees(file.crs_wkt, frame_crs, s.name)) return nullptr;
  s.grid = file;
  s.grid.band_names = {"height_m"};
  // import_dem's checks, a band of rows at a time: every height within
  // reach, some valid cell, and no more than a mesh's index holds.
  check_reach(s.grid.x_min, s.grid.y_max, 0.0, s.name);
  const std::size_t cols = s.grid.cols, band = std::max<std::size_t>(1, kBandCells / std::max<std::size_t>(cols, 1));
  std::vector<float> rows(band * cols), last(cols);
  bool any = false;
  std::uint64_t faces = 0;
  for (std::size_t r0 = 0; r0 < s.grid.rows; r0 += band) {
    const std::size_t n = std::min(band, s.grid.rows - r0);
    s.reader->read_rows(r0, n, rows.data());
    // The faces between the rows (and the band's first row and the last before it).
    if (faces == 0) {
      if (r0 > 0) faces += row_faces(last.data(), rows.data(), cols);
      for (std::size_t i = 1; i < n && faces == 0; ++i) faces += row_faces(&rows[(i - 1) * cols], &rows[i * cols], cols);
      std::copy_n(rows.begin() + static_cast<std::ptrdiff_t>((n - 1) * cols), cols, last.begin());
    }
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t c = 0; c < cols; ++c) {
        const float z = rows[i * cols + c];
        if (!std::isfinite(z)) continue;
        check_reach(0.0, 0.0, z, s.name);
        ++s.vertices;
        const std::size_t r = r0 + i;
        if (!any) s.c_lo = s.c_hi = c, s.r_lo = s.r_hi = r;
        any = true;
        s.c_lo = std::min(s.c_lo, c), s.c_hi = std::max(s.c_hi, c);
        s.r_lo = std::min(s.r_lo, r), s.r_hi = std::max(s.r_hi, r);
        s.z_lo = std::min(s.z_lo, static_cast<double>(z)), s.z_hi = std::max(s.z_hi, static_cast<double>(z));
      }
  }
  if (!any) throw Error(s.name, "the DEM has no valid cell (all no data)");
  if (s.vertices > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw Error("DEM has too many cells for a mesh");
  check_dem_faces(faces, s.name);
  return t;
}

io::TriangleMesh DemTruth::cells(std::size_t r0, std::size_t r1, std::size_t c0, std::size_t c1) {
  State& s = *state_;
  r1 = std::min(r1, s.grid.rows - 1), c1 = std::min(c1, s.grid.cols - 1);
  if (r1 <= r0 || c1 <= c0) return {};
  // mesh_from_dem of the window, its vertices then put where the whole
  // DEM's are (x_of and y_of of the whole grid's indices).
  io::Raster w;
  w.cols = c1 - c0 + 1;
  w.rows = r1 - r0 + 1;
  w.dx = s.grid.dx;
  w.dy = s.grid.dy;
  w.bands.assign(1, std::vector<float>(w.cols * w.rows));
  if (c0 == 0 && w.cols == s.grid.cols)
    s.reader->read_rows(r0, w.rows, w.bands[0].data());
  else
    s.reader->read_window(r0, w.rows, c0, w.cols, w.bands[0].data());
  io::TriangleMesh mesh = mesh_from_dem(w);
  std::size_t v = 0;
  for (std::size_t r = 0; r < w.rows; ++r)
    for (std::size_t c = 0; c < w.cols; ++c)
      if (!std::isnan(w.bands[0][r * w.cols + c])) {
        mesh.vertices[v].x() = s.grid.x_of(c0 + c);
        mesh.vertices[v].y() = s.grid.y_of(r0 + r);
        ++v;
      }
  return mesh;
}

}  // namespace auvsurvey::terrain
