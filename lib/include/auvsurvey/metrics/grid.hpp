#pragma once
// 2D products of the map (occupancy, rugosity, information gain) share one
// grid form with named layers, so every tool writes the same CSV, GeoTIFF and
// PNG from it (see "Grid tables" in auvsurvey-formats(5)).

#include <cstddef>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "auvsurvey/core/area.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/polygon.hpp"

namespace auvsurvey::metrics {

// Cells of edge `cell` covering [x_min, x_min + nx cell) x [y_min, y_min + ny cell),
// world metres; cell (i, j) has its centre at x_of(i), y_of(j) and is stored at
// j * nx + i (rows run south to north).
struct Lattice {
  double x_min = 0.0, y_min = 0.0, cell = 1.0;
  std::size_t nx = 0, ny = 0;
  double x_of(std::size_t i) const { return x_min + (static_cast<double>(i) + 0.5) * cell; }
  double y_of(std::size_t j) const { return y_min + (static_cast<double>(j) + 0.5) * cell; }
  std::size_t size() const { return nx * ny; }
};

// The lattice of cells of edge `cell` from area.min that covers `area`
// (the last row and column may reach past area.max). Throws UsageError on a
// non-positive cell or an empty area, Error when it would exceed max_cells.
Lattice lattice_over(const Area& area, double cell, std::size_t max_cells = std::size_t{1} << 27);

struct Layer {
  std::string name;            // snake_case, a CSV column and a GeoTIFF band name
  std::vector<double> values;  // one a cell; NaN: no value
  // When set, values are indices into these names (written as names in CSV).
  std::vector<std::string> categories;
  // Shown on a PNG's colour bar, e.g. "probability"; empty: from the name's
  // unit suffix (_m: m, _nats: nats, _rad: rad), else none (layer_unit).
  std::string unit;
  // What the layer holds, in a sentence, for GIS (a GeoTIFF band's
  // LONG_NAME); empty: none.
  std::string description;
};
// The layer's unit, or the one its name's suffix gives ("" when none).
std::string layer_unit(const Layer& layer);

struct Grid {
  Lattice lattice;
  std::string crs;  // the map's, e.g. "EPSG:32758"; empty when unknown
  std::vector<Layer> layers;

  Layer& add_layer(const std::string& name, std::vector<std::string> categories = {});
  const Layer* find(const std::string& name) const;
  // Throws UsageError listing the layers when `name` is not one of them.
  const Layer& layer(const std::string& name) const;
};

// Cells whose centre lies outside `area` lose every value (NaN: an empty
// field in CSV, nodata in GeoTIFF), so that a grid over a polygon's bounding
// box holds only the polygon. Returns the cells inside.
std::size_t mask_outside(Grid& grid, const io::PolygonArea& area);

enum class GridFormat { csv, geotiff, png };
// By extension: .csv, .tif/.tiff, .png; "-" is CSV. Throws UsageError
// otherwise. With a `raster_driver` (a GDAL driver name, --output-format),
// every name but .csv, .png and "-" is a raster (GridFormat::geotiff) in
// that format.
GridFormat grid_format_for(const std::string& path, const std::string& raster_driver = "");

// Long format: x_m, y_m, then one column a layer, one row a cell.
void write_grid_csv(std::ostream& out, const Grid& grid);
// Cell k's value of each layer, as write_grid_csv writes them (a category's
// name where the layer has categories).
void write_cell_values(io::CsvWriter& csv, const std::vector<Layer>& layers, std::size_t k);

// A point drawn over a PNG; one marker shape and colour a distinct kind.
struct Mark {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // world XY, metres
  std::string kind;
};

struct PngOptions {
  std::string layer;                       // empty: the first layer
  std::optional<double> min, max;          // colour scale; default the layer's range
  int min_width_px = 600;                  // small grids are enlarged, cells kept square
  // The title reads "<layer> of <map_name>", then a line with the cell size,
  // `settings` (e.g. "window 1 m") and the CRS.
  std::string map_name;
  std::string settings;
  // Polylines drawn over the map (world XY, metres), e.g. survey paths; each
  // in its own colour, in order, with its start marked, and named in the
  // legend by path_names[k] (when given). The frame widens, up to one grid
  // width a side, so that paths and marks leaving the grid stay in the
  // picture; beyond that they are clipped.
  std::vector<std::vector<Eigen::Vector2d>> paths;
  std::vector<std::string> path_names;
  std::vector<Mark> marks;                 // kinds in the legend in order of first appearance
};
// A colour-mapped quick look, north up: a title, axis ticks in world
// coordinates, a colour bar with its unit, a legend of paths and marks, a
// scale bar.
std::string render_png(const Grid& grid, const PngOptions& options);

// Reads a table with columns x_m, y_m and kind (any others are ignored), as
// plan-path --explain writes. Throws Error (file:line) on a bad number or an
// empty kind.
std::vector<Mark> read_marks(const io::CsvTable& table);
std::vector<Mark> read_marks_file(const std::string& path);

// render_png and write_grid are in the auvsurvey_metrics_output library.
// Writes the format the name asks for, atomically ("-": CSV on stdout); a
// raster in GDAL's `raster_driver` format where one is given (io::write_raster).
void write_grid(const std::string& path, const Grid& grid, const PngOptions& png = {},
                const std::string& raster_driver = "");

}  // namespace auvsurvey::metrics
