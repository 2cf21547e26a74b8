// Writing a tiled grid (metrics/tiled.hpp): the CSV in the one map's order,
// GeoTIFF tiles and their VRT mosaic.
#include <cmath>
#include <filesystem>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/quantity_error.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/raster.hpp"
#include "auvsurvey/metrics/tiled.hpp"

namespace auvsurvey::metrics {

struct TiledGridWriter::Csv {
  io::AtomicOutput out;
  std::unique_ptr<io::CsvWriter> csv;
  bool rows_only = false;
  std::ostringstream buffer;
  explicit Csv(const std::string& path) : out(path) {}
};

TiledGridWriter::TiledGridWriter(std::string csv, std::string dir) : dir_(std::move(dir)) {
  if (!csv.empty()) csv_ = std::make_unique<Csv>(csv);
  if (!dir_.empty()) {
    if (dir_.back() != '/') dir_ += '/';
    std::error_code ec;
    std::filesystem::create_directories(dir_, ec);
    if (ec) throw Error(dir_, "cannot make the folder for the tiles: " + ec.message());
  }
}

TiledGridWriter::~TiledGridWriter() = default;

void TiledGridWriter::row(const Lattice& whole, const std::vector<GridPart>& parts) {
  if (parts.empty()) return;
  if (csv_) {
    const Grid& first = parts.front().grid;
    if (!csv_->csv) {
      // As write_grid_csv writes the one map's grid.
      std::vector<std::string> header = {"x_m", "y_m"};
      for (const auto& l : first.layers) header.push_back(l.name);
      if (header_) {
        csv_->csv = std::make_unique<io::CsvWriter>(csv_->out.stream(), header, io::Digits::short15);
      } else {
        // A later job's rows: the writer's header is dropped, its rows go on to the file.
        csv_->csv = std::make_unique<io::CsvWriter>(csv_->buffer, header, io::Digits::short15);
        csv_->buffer.str("");
        csv_->rows_only = true;
      }
    }
    io::CsvWriter& csv = *csv_->csv;
    for (std::size_t jj = 0; jj < first.lattice.ny; ++jj) {
      const std::size_t j = parts.front().j0 + jj;
      for (const GridPart& part : parts) {
        const Lattice& p = part.grid.lattice;
        for (std::size_t ii = 0; ii < p.nx; ++ii) {
          const std::size_t k = jj * p.nx + ii;
          csv << whole.x_of(part.i0 + ii) << whole.y_of(j);
          write_cell_values(csv, part.grid.layers, k);
          csv.end_row();
          if (csv_->rows_only) {
            csv_->out.stream() << csv_->buffer.str();
            csv_->buffer.str("");
          }
        }
      }
    }
  }
  if (!dir_.empty())
    for (const GridPart& part : parts) {
      if (part.no_data) continue;
      const std::string name = "tile_" + std::to_string(part.key.x) + "_" + std::to_string(part.key.y) + ".tif";
      // In place at once, not at the run's end: the mosaic reads them.
      io::CommitNow now;
      write_grid(dir_ + name, part.grid);
      tiles_.push_back(dir_ + name);
    }
}

void TiledGridWriter::finish() {
  if (csv_) {
    if (!csv_->csv && !job_) throw Error(csv_->out.target(), "the grid has no cell");
    csv_->out.commit();
  }
  if (!dir_.empty() && !job_) {
    if (tiles_.empty()) throw Error(dir_, "no tile holds data: no mosaic to write");
    io::write_vrt_mosaic(dir_ + "mosaic.vrt", tiles_);
  }
}

}  // namespace auvsurvey::metrics

namespace auvsurvey::metrics {

namespace {

// A map set's outputs: one CSV and one folder (a name ending in '/') at most.
void split_tiled_outputs(const std::vector<std::string>& outputs, std::string& csv, std::string& dir) {
  for (const auto& output : outputs) {
    const bool folder = !output.empty() && output.back() == '/';
    if (!folder && grid_format_for(output) != GridFormat::csv)
      throw UsageError("-o " + output + ": a map set's grid is written as a CSV, or as GeoTIFF tiles and their mosaic "
                       "in a folder (a name ending in '/')");
    std::string& slot = folder ? dir : csv;
    if (!slot.empty()) throw UsageError("-o " + output + ": one CSV and one folder at most for a map set");
    slot = output;
  }
}

// A job of one tile row writes the CSV's header only when its row is the grid's first (the lattice's first row).
void set_tile_row_job(TiledGridWriter& writer, const map::MapSet& set, const Lattice& g, int tile_row) {
  writer.set_job(static_cast<int>(std::floor((g.y_of(0) - set.index().frame.origin.y()) / set.index().tile_edge)) ==
                 tile_row);
}

}  // namespace

TiledGridReport write_rugosity_tiles(const map::MapSet& set, const RugosityOptions& options,
                                     const std::vector<std::string>& outputs, const ProgressFn& progress,
                                     std::optional<int> tile_row) {
  std::string csv, dir;
  split_tiled_outputs(outputs, csv, dir);
  TiledGridWriter writer(csv, dir);
  if (tile_row) {
    if (!options.area)
      throw QuantityError("area", " must be given for a job of one tile row, so that every job computes the same grid");
    set_tile_row_job(writer, set,
                     lattice_over(map_set_area(set, options.area), options.cell.value_or(set.index().resolution),
                                  std::size_t{1} << 42),
                     *tile_row);
  }
  const TiledGridReport report = rugosity_tiles(
      set, options, [&](const Lattice& g, const std::vector<GridPart>& row) { writer.row(g, row); }, std::nullopt,
      progress, tile_row);
  writer.finish();
  return report;
}

TiledGridReport write_infogain_tiles(const map::MapSet& set, const std::optional<Area>& area, double step,
                                     const InfoGainOptions& options, const std::vector<std::string>& outputs,
                                     const ProgressFn& progress, std::optional<int> tile_row) {
  std::string csv, dir;
  split_tiled_outputs(outputs, csv, dir);
  TiledGridWriter writer(csv, dir);
  if (tile_row) {
    // The default area, the bounds of every tile's voxels, would read the whole set in every job.
    if (!area)
      throw QuantityError("area", " must be given for a job of one tile row, so that every job computes the same grid");
    set_tile_row_job(writer, set, lattice_over(map_set_area(set, area), step, std::size_t{1} << 22), *tile_row);
  }
  const TiledGridReport report = infogain_tiles(
      set, area, step, options, [&](const Lattice& g, const std::vector<GridPart>& row) { writer.row(g, row); },
      std::nullopt, progress, tile_row);
  writer.finish();
  return report;
}

}  // namespace auvsurvey::metrics
