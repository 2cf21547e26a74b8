#include "auvsurvey/metrics/grid.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/file.hpp"

namespace auvsurvey::metrics {

Lattice lattice_over(const Area& area, double cell, std::size_t max_cells) {
  if (!std::isfinite(cell) || cell <= 0.0) throw UsageError("grid cell size must be a positive number of metres");
  if (!area.min.allFinite() || !area.max.allFinite() || (area.max.array() <= area.min.array()).any())
    throw UsageError("grid area must have finite corners with xmin < xmax and ymin < ymax");
  const Eigen::Vector2d extent = area.max - area.min;
  // A relative slack keeps an area that is an exact multiple of the cell from
  // gaining a sliver column through rounding.
  const double nx = std::max(1.0, std::ceil(extent.x() / cell - 1e-9));
  const double ny = std::max(1.0, std::ceil(extent.y() / cell - 1e-9));
  if (nx * ny > static_cast<double>(max_cells))
    throw Error("a grid of " + std::to_string(static_cast<long long>(nx)) + " x " +
                std::to_string(static_cast<long long>(ny)) + " cells is larger than the limit of " +
                std::to_string(max_cells) + "; use a coarser cell or a smaller area");
  Lattice lattice;
  lattice.x_min = area.min.x();
  lattice.y_min = area.min.y();
  lattice.cell = cell;
  lattice.nx = static_cast<std::size_t>(nx);
  lattice.ny = static_cast<std::size_t>(ny);
  return lattice;
}

std::string layer_unit(const Layer& layer) {
  if (!layer.unit.empty()) return layer.unit;
  auto ends = [&](const std::string& suffix) {
    return layer.name.size() > suffix.size() &&
           layer.name.compare(layer.name.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (ends("_m")) return "m";
  if (ends("_nats")) return "nats";
  if (ends("_rad")) return "rad";
  return "";
}

std::size_t mask_outside(Grid& grid, const io::PolygonArea& area) {
  const Lattice& g = grid.lattice;
  std::size_t inside = 0;
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx; ++i) {
      if (area.contains(Eigen::Vector2d(g.x_of(i), g.y_of(j)))) {
        ++inside;
        continue;
      }
      for (Layer& layer : grid.layers) layer.values[j * g.nx + i] = std::numeric_limits<double>::quiet_NaN();
    }
  return inside;
}

Layer& Grid::add_layer(const std::string& name, std::vector<std::string> categories) {
  Layer layer;
  layer.name = name;
  layer.values.assign(lattice.size(), std::numeric_limits<double>::quiet_NaN());
  layer.categories = std::move(categories);
  layers.push_back(std::move(layer));
  return layers.back();
}

const Layer* Grid::find(const std::string& name) const {
  for (const auto& l : layers)
    if (l.name == name) return &l;
  return nullptr;
}

const Layer& Grid::layer(const std::string& name) const {
  if (const Layer* l = find(name)) return *l;
  std::string names;
  for (const auto& l : layers) names += (names.empty() ? "" : ", ") + l.name;
  throw UsageError("no layer '" + name + "' (layers: " + names + ")");
}

GridFormat grid_format_for(const std::string& path, const std::string& raster_driver) {
  if (path == "-") return GridFormat::csv;
  const std::string ext = io::extension(path);
  if (ext == "csv") return GridFormat::csv;
  if (ext == "png") return GridFormat::png;
  if (ext == "tif" || ext == "tiff" || !raster_driver.empty()) return GridFormat::geotiff;
  throw UsageError("output '" + path + "' must end in .csv, .tif, .tiff or .png (or be '-' for CSV)");
}

void write_cell_values(io::CsvWriter& csv, const std::vector<Layer>& layers, std::size_t k) {
  for (const auto& l : layers) {
    const double v = l.values[k];
    if (!l.categories.empty() && std::isfinite(v) && v >= 0 && v < static_cast<double>(l.categories.size()))
      csv << l.categories[static_cast<std::size_t>(v)];
    else
      csv << v;
  }
}

void write_grid_csv(std::ostream& out, const Grid& grid) {
  std::vector<std::string> header = {"x_m", "y_m"};
  for (const auto& l : grid.layers) header.push_back(l.name);
  io::CsvWriter csv(out, header, io::Digits::short15);
  const Lattice& g = grid.lattice;
  for (std::size_t j = 0; j < g.ny; ++j) {
    for (std::size_t i = 0; i < g.nx; ++i) {
      const std::size_t k = j * g.nx + i;
      csv << g.x_of(i) << g.y_of(j);
      write_cell_values(csv, grid.layers, k);
      csv.end_row();
    }
  }
}

std::vector<Mark> read_marks(const io::CsvTable& table) {
  const std::size_t cx = table.column("x_m"), cy = table.column("y_m"), ck = table.column("kind");
  std::vector<Mark> marks;
  marks.reserve(table.rows());
  for (std::size_t r = 0; r < table.rows(); ++r) {
    Mark m;
    m.position = {table.number(r, cx), table.number(r, cy)};
    m.kind = table.field(r, ck);
    if (m.kind.empty()) throw Error(table.name(), table.line_of(r), "column kind: empty");
    marks.push_back(std::move(m));
  }
  return marks;
}

std::vector<Mark> read_marks_file(const std::string& path) { return read_marks(io::CsvTable::read(path)); }

}  // namespace auvsurvey::metrics
