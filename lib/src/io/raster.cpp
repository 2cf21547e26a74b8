#include "auvsurvey/io/raster.hpp"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <cpl_string.h>
#include <cpl_vsi.h>
#include <gdal_priv.h>
#include <gdal_rat.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/provenance.hpp"
#include "auvsurvey/io/file.hpp"
#include "gdal_errors.hpp"

namespace auvsurvey::io {
namespace {

using detail::GdalErrors;

// Rasters larger than this many cells (all bands together, 512 MiB of
// floats) are refused, so a header claiming a huge size cannot exhaust
// memory. A size check of the file is no bound: a sparse GeoTIFF (tiles of
// offset 0, which GDAL reads as nodata) of 4.5 KB claimed 2^29 cells and
// terrain-make read them, past 60 s and 14 GB. A 1 cm DEM of 100 x 130 m
// fits.
constexpr std::uint64_t kMaxRasterCells = std::uint64_t{1} << 27;
// GDAL decodes a block (a tile or a strip) at a time, of every band at once
// when they are interleaved by pixel: a header of a few bytes can claim 32,769
// bands in 256 x 256 tiles, 8.6 GB for one block of an 8 x 8 raster. A grid
// has tens of layers, and a block of a real raster a few megabytes.
constexpr int kMaxRasterBands = 1024;
constexpr std::uint64_t kMaxBlockBytes = std::uint64_t{1} << 28;

void register_gdal() {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
}

// The unit a band name's suffix gives (auvsurvey's snake_case names end in
// their unit), for bands written without one.
std::string unit_from_name(const std::string& name) {
  for (const char* suffix : {"_m", "_rad", "_nats"}) {
    const std::string s = suffix;
    if (name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0) return s.substr(1);
  }
  return "";
}

// Category names as GDAL keeps them, and as a thematic raster attribute
// table (VALUE, NAME), which QGIS's paletted renderer reads.
void set_categories(GDALRasterBand* band, const std::vector<std::string>& names) {
  std::vector<char*> list;
  for (const auto& n : names) list.push_back(const_cast<char*>(n.c_str()));
  list.push_back(nullptr);
  band->SetCategoryNames(list.data());
  GDALDefaultRasterAttributeTable rat;
  rat.SetTableType(GRTT_THEMATIC);
  rat.CreateColumn("VALUE", GFT_Integer, GFU_MinMax);
  rat.CreateColumn("NAME", GFT_String, GFU_Name);
  rat.SetRowCount(static_cast<int>(names.size()));
  std::string inline_list;
  for (std::size_t k = 0; k < names.size(); ++k) {
    rat.SetValue(static_cast<int>(k), 0, static_cast<int>(k));
    rat.SetValue(static_cast<int>(k), 1, names[k].c_str());
    inline_list += (k ? "," : "") + std::to_string(k) + ":" + names[k];
  }
  band->SetDefaultRAT(&rat);
  // Inside the file too: the sidecar is lost when the file alone is copied.
  band->SetMetadataItem("CATEGORIES", inline_list.c_str());
}

struct DatasetCloser {
  void operator()(GDALDataset* d) const { GDALClose(GDALDataset::ToHandle(d)); }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

std::string unique_vsimem_name(const std::string& suffix) {
  static std::atomic<unsigned long> counter{0};
  return "/vsimem/auvsurvey_" + std::to_string(reinterpret_cast<std::uintptr_t>(&counter)) + "_" +
         std::to_string(counter++) + suffix;
}

// A file placed in GDAL's memory filesystem for the lifetime of the object.
class MemFile {
 public:
  MemFile(std::string name, std::string bytes) : name_(std::move(name)), bytes_(std::move(bytes)) {
    VSILFILE* f = VSIFileFromMemBuffer(name_.c_str(), reinterpret_cast<GByte*>(bytes_.data()), bytes_.size(), FALSE);
    if (!f) throw Error("cannot create GDAL in-memory file");
    VSIFCloseL(f);
  }
  ~MemFile() { VSIUnlink(name_.c_str()); }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  std::string bytes_;
};

// libtiff and GDAL take a classic TIFF whose size tags were changed: a width
// of 65535 over tiles that cover 80 columns reads as a huge raster of missing
// blocks (minutes of work downstream), and a ModelTiepoint without its
// ModelPixelScale reads as cells of 1 m. Checked here on the first IFD.
// `bytes` is the file's head, or all of it when `complete`; a directory past
// the head is left to GDAL.
void check_tiff_structure(const std::string& bytes, bool complete, const std::string& name) {
  if (bytes.size() < 8) return;
  const bool little = bytes.compare(0, 4, std::string("II*\0", 4)) == 0;
  if (!little && bytes.compare(0, 4, std::string("MM\0*", 4)) != 0) return;  // not classic TIFF (BigTIFF, other)
  auto u16 = [&](std::size_t at) -> std::uint32_t {
    if (at + 2 > bytes.size()) throw Error(name, "truncated TIFF directory");
    const auto a = static_cast<std::uint8_t>(bytes[at]), b = static_cast<std::uint8_t>(bytes[at + 1]);
    return little ? (a | b << 8) : (a << 8 | b);
  };
  auto u32 = [&](std::size_t at) -> std::uint32_t {
    return little ? (u16(at) | u16(at + 2) << 16) : (u16(at) << 16 | u16(at + 2));
  };
  const std::size_t ifd = u32(4);
  if (!complete && ifd + 2 > bytes.size()) return;
  const std::uint32_t entries = u16(ifd);
  if (!complete && ifd + 2 + 12 * std::size_t{entries} > bytes.size()) return;
  std::map<std::uint32_t, std::pair<std::uint32_t, std::uint32_t>> tags;  // tag -> (type, count)
  std::map<std::uint32_t, std::uint32_t> values;                          // first value of SHORT/LONG tags
  for (std::uint32_t k = 0; k < entries; ++k) {
    const std::size_t at = ifd + 2 + 12 * std::size_t{k};
    const std::uint32_t tag = u16(at), type = u16(at + 2), count = u32(at + 4);
    tags[tag] = {type, count};
    if (count >= 1 && type == 3) values[tag] = u16(at + 8);
    if (count >= 1 && type == 4 && count == 1) values[tag] = u32(at + 8);
  }
  auto value = [&](std::uint32_t tag, std::uint32_t fallback) {
    auto it = values.find(tag);
    return it == values.end() ? fallback : it->second;
  };
  const std::uint64_t width = value(256, 0), height = value(257, 0);
  const std::uint64_t planes = value(284, 1) == 2 ? value(277, 1) : 1;  // PlanarConfiguration separate
  if (width == 0 || height == 0) return;  // GDAL reports these itself
  std::uint64_t blocks = 0, declared = 0;
  if (tags.count(324)) {  // TileOffsets
    const std::uint64_t tw = value(322, 0), th = value(323, 0);
    if (tw == 0 || th == 0) throw Error(name, "TIFF tiles have no width or height");
    blocks = (width + tw - 1) / tw * ((height + th - 1) / th) * planes;
    declared = tags[324].second;
  } else if (tags.count(273)) {  // StripOffsets
    const std::uint64_t rows = std::min<std::uint64_t>(value(278, static_cast<std::uint32_t>(height)), height);
    if (rows == 0) throw Error(name, "TIFF strips have no rows");
    blocks = (height + rows - 1) / rows * planes;
    declared = tags[273].second;
  }
  if (blocks != 0 && declared != blocks)
    throw Error(name, "TIFF of " + std::to_string(width) + " x " + std::to_string(height) + " cells needs " +
                          std::to_string(blocks) + " tiles or strips, its directory holds " + std::to_string(declared));
  const bool tiepoint = tags.count(33922) && tags[33922].second >= 6;
  const bool scale = tags.count(33550) && tags[33550].second >= 2;
  const bool transform = tags.count(34264) && tags[34264].second == 16;
  if ((tags.count(33922) || tags.count(33550) || tags.count(34264)) && !((tiepoint && scale) || transform))
    throw Error(name, "GeoTIFF georeferencing is incomplete (ModelTiepoint needs ModelPixelScale, or a ModelTransformation)");
}

std::string read_head(const std::string& path, std::size_t n) {
  std::ifstream in(path, std::ios::binary);
  std::string head(n, '\0');
  in.read(head.data(), static_cast<std::streamsize>(n));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return head;
}

}  // namespace

namespace {

// A raster opened for reading, checked as read_raster checks it (the file,
// its TIFF structure, its size, bands and blocks, its georeferencing), with
// its grid in `header` (no bands yet; every band's name).
struct OpenRaster {
  std::string name;
  std::unique_ptr<MemFile> stdin_copy;
  std::unique_ptr<GdalErrors> errors;
  DatasetPtr ds;
  Raster header;
  bool south_up = false;
};

void open_raster(const std::string& path, OpenRaster& o, bool limit_cells) {
  register_gdal();
  const std::string name = display_name(path);
  o.name = name;
  std::string open_path = path;
  if (path == "-") {
    std::string bytes = read_file(path);
    check_tiff_structure(bytes, true, name);
    o.stdin_copy = std::make_unique<MemFile>(unique_vsimem_name(".raster"), std::move(bytes));
    open_path = o.stdin_copy->name();
  } else {
    // A missing, unreadable or empty file gets a clearer message from us than from GDAL.
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0 || ::access(path.c_str(), R_OK) != 0)
      throw Error(name, std::string("cannot open: ") + std::strerror(errno));
    if (S_ISDIR(st.st_mode)) throw Error(name, "is a directory");
    if (S_ISREG(st.st_mode) && st.st_size == 0) throw Error(name, "empty file, not a raster");
  }
  if (path != "-") {
    // The first IFD lies near the start of the files GDAL writes.
    const std::string head = read_head(path, 1 << 20);
    check_tiff_structure(head, head.size() < (1 << 20), name);
  }
  o.errors = std::make_unique<GdalErrors>(name, open_path);
  GdalErrors& errors = *o.errors;
  o.ds.reset(GDALDataset::Open(open_path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  DatasetPtr& ds = o.ds;
  if (!ds) throw Error(name, "not a raster GDAL can read" + (errors.failed() ? ": " + errors.last() : std::string()));
  const int cols = ds->GetRasterXSize(), rows = ds->GetRasterYSize(), bands = ds->GetRasterCount();
  if (cols <= 0 || rows <= 0 || bands <= 0) throw Error(name, "raster has no cells or no bands");
  const std::uint64_t cells = static_cast<std::uint64_t>(cols) * static_cast<std::uint64_t>(rows);
  if (limit_cells && cells * static_cast<std::uint64_t>(bands) > kMaxRasterCells)
    throw Error(name, "raster of " + std::to_string(cols) + " x " + std::to_string(rows) + " x " +
                          std::to_string(bands) + " cells is larger than the limit of " +
                          std::to_string(kMaxRasterCells) + " cells");
  if (bands > kMaxRasterBands)
    throw Error(name, "raster of " + std::to_string(bands) + " bands: more than " + std::to_string(kMaxRasterBands));
  const char* interleave = ds->GetMetadataItem("INTERLEAVE", "IMAGE_STRUCTURE");
  const std::uint64_t bands_a_block =
      interleave && std::string(interleave) == "BAND" ? 1 : static_cast<std::uint64_t>(bands);
  for (int b = 1; b <= bands; ++b) {
    int block_cols = 0, block_rows = 0;
    GDALRasterBand* band = ds->GetRasterBand(b);
    band->GetBlockSize(&block_cols, &block_rows);
    const std::uint64_t bytes = static_cast<std::uint64_t>(std::max(block_cols, 0)) *
                                static_cast<std::uint64_t>(std::max(block_rows, 0)) * bands_a_block *
                                static_cast<std::uint64_t>(std::max(GDALGetDataTypeSizeBytes(band->GetRasterDataType()), 1));
    if (bytes > kMaxBlockBytes)
      throw Error(name, "a block (tile or strip) of " + std::to_string(block_cols) + " x " + std::to_string(block_rows) +
                            " cells x " + std::to_string(bands_a_block) + " bands takes " + std::to_string(bytes) +
                            " bytes, more than the limit of " + std::to_string(kMaxBlockBytes));
  }

  Raster& r = o.header;
  r.cols = static_cast<std::size_t>(cols);
  r.rows = static_cast<std::size_t>(rows);
  double gt[6] = {0.0, 1.0, 0.0, 0.0, 0.0, -1.0};
  const bool georeferenced = ds->GetGeoTransform(gt) == CE_None;
  // A GeoTIFF that names its CRS but lost its pixel size (a ModelPixelScale
  // of count 0, say) is broken, not a plain picture of one unit a cell.
  const char* projection = ds->GetProjectionRef();
  if (!georeferenced && projection && *projection)
    throw Error(name, "raster has a coordinate reference system but no cell size or origin (geotransform)");
  if (!georeferenced) {
    // No georeferencing: one unit a cell, row 0 at the top, the grid starting at the origin.
    gt[0] = 0.0;
    gt[1] = 1.0;
    gt[3] = static_cast<double>(rows);
    gt[5] = -1.0;
  }
  for (double g : gt)
    if (!std::isfinite(g)) throw Error(name, "raster geotransform has a non-finite term");
  if (gt[2] != 0.0 || gt[4] != 0.0) throw Error(name, "rotated or sheared rasters are not supported (geotransform terms 2 and 4 must be 0)");
  if (gt[1] <= 0.0 || gt[5] == 0.0) throw Error(name, "raster cell size must be positive");
  o.south_up = gt[5] > 0.0;
  r.dx = gt[1];
  r.dy = std::abs(gt[5]);
  r.x_min = gt[0];
  r.y_max = o.south_up ? gt[3] + gt[5] * rows : gt[3];
  if (const char* wkt = ds->GetProjectionRef(); wkt) r.crs_wkt = wkt;
  for (int b = 1; b <= bands; ++b) {
    GDALRasterBand* band = ds->GetRasterBand(b);
    std::string band_name = band->GetDescription() ? band->GetDescription() : "";
    r.band_names.push_back(band_name.empty() ? "band_" + std::to_string(b) : band_name);
  }
}

// One row of a band as read_raster reads it: float, NaN where the mask band
// (a nodata value, an alpha band, an external mask) says no data, and where
// the value is infinite. `row` is the file's row.
// Columns [col0, col0 + cols) of the row (all of them by default).
void read_band_row(OpenRaster& o, int b, int row, float* values, std::vector<GByte>& mask_row, int col0 = 0,
                   int cols = -1) {
  GDALRasterBand* band = o.ds->GetRasterBand(b);
  if (cols < 0) cols = static_cast<int>(o.header.cols);
  GDALRasterBand* mask = band->GetMaskBand();
  const bool all_valid = band->GetMaskFlags() == GMF_ALL_VALID;
  mask_row.resize(static_cast<std::size_t>(cols));
  if (band->RasterIO(GF_Read, col0, row, cols, 1, values, cols, 1, GDT_Float32, 0, 0) != CE_None)
    throw Error(o.name, "cannot read band " + std::to_string(b) + " row " + std::to_string(row) + ": " + o.errors->last());
  if (!all_valid && mask &&
      mask->RasterIO(GF_Read, col0, row, cols, 1, mask_row.data(), cols, 1, GDT_Byte, 0, 0) != CE_None)
    throw Error(o.name, "cannot read the mask of band " + std::to_string(b) + ": " + o.errors->last());
  for (int c = 0; c < cols; ++c) {
    float& v = values[c];
    // Infinite cells are treated as no data, like NaN.
    if ((!all_valid && mask_row[static_cast<std::size_t>(c)] == 0) || !std::isfinite(v))
      v = std::numeric_limits<float>::quiet_NaN();
  }
}

}  // namespace

Raster read_raster(const std::string& path) {
  OpenRaster o;
  open_raster(path, o, true);
  Raster r = o.header;
  const std::size_t cells = r.cols * r.rows;
  const int rows = static_cast<int>(r.rows);
  std::vector<float> row_values(r.cols);
  std::vector<GByte> row_mask;
  for (int b = 1; b <= static_cast<int>(r.band_names.size()); ++b) {
    // Grown row by row (reserve only maps address space), so a header that
    // claims more rows than the file holds fails before memory is touched.
    std::vector<float> values;
    values.reserve(cells);
    for (int row = 0; row < rows; ++row) {
      read_band_row(o, b, row, row_values.data(), row_mask);
      values.insert(values.end(), row_values.begin(), row_values.end());
    }
    if (o.south_up)
      for (std::size_t top = 0, bottom = r.rows - 1; top < bottom; ++top, --bottom)
        std::swap_ranges(values.begin() + static_cast<std::ptrdiff_t>(top * r.cols),
                         values.begin() + static_cast<std::ptrdiff_t>((top + 1) * r.cols),
                         values.begin() + static_cast<std::ptrdiff_t>(bottom * r.cols));
    r.bands.push_back(std::move(values));
  }
  return r;
}

struct RasterRowReader::State {
  OpenRaster open;
  std::vector<GByte> mask_row;
  int block_rows = 1;
  long long cached_block_row = -1;  // the row of blocks GDAL's cache holds
};

RasterRowReader::RasterRowReader(const std::string& path) : state_(std::make_unique<State>()) {
  open_raster(path, state_->open, false);
  int block_cols = 0;
  state_->open.ds->GetRasterBand(1)->GetBlockSize(&block_cols, &state_->block_rows);
  state_->block_rows = std::max(state_->block_rows, 1);
}

RasterRowReader::~RasterRowReader() = default;

const Raster& RasterRowReader::header() const { return state_->open.header; }

void RasterRowReader::read_rows(std::size_t row0, std::size_t rows, float* out) {
  OpenRaster& o = state_->open;
  if (row0 > o.header.rows || rows > o.header.rows - row0) throw Error(o.name, "rows read past the raster's end");
  GDALRasterBand* band = o.ds->GetRasterBand(1);
  for (std::size_t i = 0; i < rows; ++i) {
    const std::size_t north_up = row0 + i, file_row = o.south_up ? o.header.rows - 1 - north_up : north_up;
    // GDAL keeps the blocks it decoded until its cache (5 % of the memory)
    // is full: a row of blocks read is dropped once the next one is reached,
    // so memory stays one row of blocks whatever the raster's size.
    const long long block_row = static_cast<long long>(file_row) / state_->block_rows;
    if (block_row != state_->cached_block_row) {
      if (state_->cached_block_row >= 0) {
        band->FlushCache(false);
        if (GDALRasterBand* mask = band->GetMaskBand(); mask && mask != band) mask->FlushCache(false);
      }
      state_->cached_block_row = block_row;
    }
    read_band_row(o, 1, static_cast<int>(file_row), out + i * o.header.cols, state_->mask_row);
  }
}

void RasterRowReader::read_window(std::size_t row0, std::size_t rows, std::size_t col0, std::size_t cols, float* out) {
  OpenRaster& o = state_->open;
  if (row0 > o.header.rows || rows > o.header.rows - row0 || col0 > o.header.cols || cols > o.header.cols - col0)
    throw Error(o.name, "a window read past the raster's edge");
  GDALRasterBand* band = o.ds->GetRasterBand(1);
  for (std::size_t i = 0; i < rows; ++i) {
    const std::size_t north_up = row0 + i, file_row = o.south_up ? o.header.rows - 1 - north_up : north_up;
    read_band_row(o, 1, static_cast<int>(file_row), out + i * cols, state_->mask_row, static_cast<int>(col0),
                  static_cast<int>(cols));
  }
  band->FlushCache(false);
  if (GDALRasterBand* mask = band->GetMaskBand(); mask && mask != band) mask->FlushCache(false);
  state_->cached_block_row = -1;
}

namespace {

// What write_geotiff and GeoTiffRowWriter both check of a raster to write,
// bands aside.
void check_geotiff_header(const std::string& path, const Raster& raster) {
  if (raster.cols == 0 || raster.rows == 0) throw Error(path, "raster to write is empty");
  if (raster.cols > static_cast<std::size_t>(std::numeric_limits<int>::max()) ||
      raster.rows > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw Error(path, "raster is too large for GeoTIFF");
  if (!(raster.dx > 0.0) || !(raster.dy > 0.0) || !std::isfinite(raster.x_min) || !std::isfinite(raster.y_max))
    throw Error(path, "raster georeferencing is not finite and positive");
}

// The GeoTIFF dataset both writers fill: float32, DEFLATE with the floating
// point predictor, 256 x 256 tiles, georeferenced, with what made it.
GDALDataset* create_geotiff(const std::string& gdal_path, const std::string& path, const Raster& raster, int bands,
                            const GdalErrors& errors) {
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (!driver) throw Error(path, "GDAL has no GTiff driver");
  char** options = nullptr;
  options = CSLSetNameValue(options, "COMPRESS", "DEFLATE");
  options = CSLSetNameValue(options, "PREDICTOR", "3");
  options = CSLSetNameValue(options, "TILED", "YES");
  options = CSLSetNameValue(options, "BIGTIFF", "IF_SAFER");
  GDALDataset* created = driver->Create(gdal_path.c_str(), static_cast<int>(raster.cols),
                                        static_cast<int>(raster.rows), bands, GDT_Float32, options);
  CSLDestroy(options);
  if (!created) throw Error(path, "cannot create GeoTIFF: " + errors.last());
  return created;
}

void describe_geotiff(GDALDataset* ds, const std::string& path, const Raster& raster, const GdalErrors& errors) {
  double gt[6] = {raster.x_min, raster.dx, 0.0, raster.y_max, 0.0, -raster.dy};
  ds->SetGeoTransform(gt);
  if (!raster.crs_wkt.empty() && ds->SetProjection(raster.crs_wkt.c_str()) != CE_None)
    throw Error(path, "GDAL refuses the CRS: " + errors.last());
  // What made the file: the TIFF's own Software tag, and GDAL metadata.
  const Provenance made_by = provenance();
  for (const auto& [key, value] : raster.metadata) ds->SetMetadataItem(key.c_str(), value.c_str());
  ds->SetMetadataItem("TIFFTAG_SOFTWARE", ("auvsurvey " + made_by.version).c_str());
  ds->SetMetadataItem("AUVSURVEY_VERSION", made_by.version.c_str());
  if (!made_by.command.empty()) ds->SetMetadataItem("AUVSURVEY_COMMAND", made_by.command.c_str());
}

void describe_geotiff_band(GDALRasterBand* band, const Raster& raster, std::size_t i) {
  band->SetNoDataValue(std::numeric_limits<double>::quiet_NaN());
  const std::string name = i < raster.band_names.size() ? raster.band_names[i] : std::string();
  if (!name.empty()) band->SetDescription(name.c_str());
  const std::string unit =
      i < raster.band_units.size() && !raster.band_units[i].empty() ? raster.band_units[i] : unit_from_name(name);
  if (!unit.empty()) band->SetUnitType(unit.c_str());
  if (i < raster.band_long_names.size() && !raster.band_long_names[i].empty())
    band->SetMetadataItem("LONG_NAME", raster.band_long_names[i].c_str());
  if (i < raster.band_categories.size() && !raster.band_categories[i].empty())
    set_categories(band, raster.band_categories[i]);
}

// GeoTIFF keeps category names and attribute tables in GDAL's sidecar,
// <path>.aux.xml, which GDAL (and QGIS) read with the file. It is written
// beside the file, in the same commit group, so both appear together; where
// GDAL made none, a sidecar the replaced file left is emptied (its
// statistics or categories would be read as this file's).
void commit_sidecar(const std::string& path, const std::string& made_aux) {
  if (path == "-") return;
  const std::string sidecar = path + ".aux.xml";
  vsi_l_offset aux_length = 0;
  GByte* aux = VSIGetMemFileBuffer(made_aux.c_str(), &aux_length, FALSE);
  std::string on_disk;
  VSIStatBufL made_st;
  if (!aux && made_aux.rfind("/vsimem/", 0) != 0 && VSIStatL(made_aux.c_str(), &made_st) == 0) {
    on_disk = read_file(made_aux);
    aux = reinterpret_cast<GByte*>(on_disk.data());
    aux_length = on_disk.size();
  }
  struct stat st;
  if (aux) {
    AtomicOutput side(sidecar);
    side.stream().write(reinterpret_cast<const char*>(aux), static_cast<std::streamsize>(aux_length));
    side.commit();
  } else if (::stat(sidecar.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
    write_file_atomically(sidecar, "<PAMDataset>\n</PAMDataset>\n");
  }
}

}  // namespace

void write_geotiff(const std::string& path, const Raster& raster) {
  register_gdal();
  check_geotiff_header(path, raster);
  if (raster.bands.empty()) throw Error(path, "raster to write is empty");
  for (const auto& band : raster.bands)
    if (band.size() != raster.cols * raster.rows) throw Error(path, "raster band size does not match cols x rows");

  GdalErrors errors(path);
  // Written in GDAL's memory filesystem, then committed through AtomicOutput:
  // the target appears only when complete, and "-" writes to stdout.
  const std::string mem = unique_vsimem_name(".tif");
  const int bands = static_cast<int>(raster.bands.size());
  GDALDataset* created = create_geotiff(mem, path, raster, bands, errors);
  struct Unlink {
    std::string name;
    ~Unlink() {
      VSIUnlink(name.c_str());
      VSIUnlink((name + ".aux.xml").c_str());
    }
  } unlink_mem{mem};
  {
    DatasetPtr ds(created);
    describe_geotiff(ds.get(), path, raster, errors);
    for (int b = 0; b < bands; ++b) {
      GDALRasterBand* band = ds->GetRasterBand(b + 1);
      describe_geotiff_band(band, raster, static_cast<std::size_t>(b));
      auto& data = const_cast<std::vector<float>&>(raster.bands[static_cast<std::size_t>(b)]);
      if (band->RasterIO(GF_Write, 0, 0, static_cast<int>(raster.cols), static_cast<int>(raster.rows), data.data(),
                         static_cast<int>(raster.cols), static_cast<int>(raster.rows), GDT_Float32, 0, 0) != CE_None)
        throw Error(path, "cannot write GeoTIFF band: " + errors.last());
    }
  }  // closing the dataset writes the file
  if (errors.failed()) throw Error(path, "writing GeoTIFF failed: " + errors.last());
  vsi_l_offset length = 0;
  GByte* bytes = VSIGetMemFileBuffer(mem.c_str(), &length, FALSE);
  if (!bytes) throw Error(path, "GeoTIFF was not produced");
  AtomicOutput out(path);
  out.stream().write(reinterpret_cast<const char*>(bytes), static_cast<std::streamsize>(length));
  out.commit();
  commit_sidecar(path, mem + ".aux.xml");
}

struct GeoTiffRowWriter::State {
  std::string path, gdal_path;
  std::unique_ptr<AtomicOutput> out;  // its temporary is what GDAL writes into, or (stdout, a device) none
  DatasetPtr ds;
  Raster header;
  int bands = 0, block_rows = 0;
  std::size_t next_row = 0;    // the first row not yet given
  std::size_t block_row0 = 0;  // the first row of the block row being gathered
  std::vector<std::vector<float>> pending;  // each band's rows from block_row0 to next_row
  bool closed = false;
  ~State() {
    // A writer dropped unfinished (an exception on the way) closes quietly.
    CPLPushErrorHandler(CPLQuietErrorHandler);
    ds.reset();
    CPLPopErrorHandler();
    // The copy in GDAL's memory filesystem of a raster for stdout or a device.
    if (gdal_path.rfind("/vsimem/", 0) == 0) VSIUnlink(gdal_path.c_str());
    VSIUnlink((gdal_path + ".aux.xml").c_str());
  }
};

GeoTiffRowWriter::GeoTiffRowWriter(const std::string& path, const Raster& header, int bands)
    : state_(std::make_unique<State>()) {
  register_gdal();
  check_geotiff_header(path, header);
  if (bands < 1 || bands > kMaxRasterBands) throw Error(path, "raster to write has no bands or too many");
  State& s = *state_;
  s.path = path;
  s.header = header;
  s.header.bands.clear();
  s.bands = bands;
  // GDAL writes straight into the temporary AtomicOutput makes beside the
  // target (renamed into place by commit), so the compressed file is never
  // held; stdout or a device gets it through GDAL's memory filesystem.
  s.out = std::make_unique<AtomicOutput>(path);
  s.gdal_path = s.out->temporary();
  if (s.gdal_path.empty()) s.gdal_path = unique_vsimem_name(".tif");
  // GDAL's messages are taken call by call: its handlers are a stack on the
  // calling thread.
  GdalErrors errors(path, s.gdal_path);
  s.ds.reset(create_geotiff(s.gdal_path, path, s.header, bands, errors));
  describe_geotiff(s.ds.get(), path, s.header, errors);
  for (int b = 0; b < bands; ++b) describe_geotiff_band(s.ds->GetRasterBand(b + 1), s.header, static_cast<std::size_t>(b));
  int block_cols = 0;
  s.ds->GetRasterBand(1)->GetBlockSize(&block_cols, &s.block_rows);
  if (s.block_rows < 1) throw Error(path, "GDAL gives the GeoTIFF no block size");
  s.pending.assign(static_cast<std::size_t>(bands), {});
}

GeoTiffRowWriter::~GeoTiffRowWriter() = default;

void GeoTiffRowWriter::write_rows(std::size_t rows, const std::vector<const float*>& bands) {
  State& s = *state_;
  if (s.closed) throw Error(s.path, "GeoTIFF rows written after commit");
  if (bands.size() != static_cast<std::size_t>(s.bands)) throw Error(s.path, "rows given for the wrong number of bands");
  if (rows > s.header.rows - s.next_row) throw Error(s.path, "more rows written than the raster holds");
  const std::size_t cols = s.header.cols;
  GdalErrors errors(s.path, s.gdal_path);
  std::size_t done = 0;
  while (done < rows) {
    // Gathered into whole block rows, each written once and flushed at once:
    // GDAL writes the tiles in the order the whole raster's write makes,
    // and no tile is read back or rewritten.
    const std::size_t block_end = std::min(s.header.rows, s.block_row0 + static_cast<std::size_t>(s.block_rows));
    const std::size_t take = std::min(rows - done, block_end - s.next_row);
    for (int b = 0; b < s.bands; ++b) {
      const float* from = bands[static_cast<std::size_t>(b)] + done * cols;
      s.pending[static_cast<std::size_t>(b)].insert(s.pending[static_cast<std::size_t>(b)].end(), from, from + take * cols);
    }
    done += take;
    s.next_row += take;
    if (s.next_row < block_end) continue;
    const int n = static_cast<int>(block_end - s.block_row0);
    for (int b = 0; b < s.bands; ++b) {
      GDALRasterBand* band = s.ds->GetRasterBand(b + 1);
      if (band->RasterIO(GF_Write, 0, static_cast<int>(s.block_row0), static_cast<int>(cols), n,
                         s.pending[static_cast<std::size_t>(b)].data(), static_cast<int>(cols), n, GDT_Float32, 0,
                         0) != CE_None)
        throw Error(s.path, "cannot write GeoTIFF rows: " + errors.last());
      s.pending[static_cast<std::size_t>(b)].clear();
    }
    for (int b = 0; b < s.bands; ++b)
      if (s.ds->GetRasterBand(b + 1)->FlushCache(false) != CE_None)
        throw Error(s.path, "cannot write GeoTIFF rows: " + errors.last());
    s.block_row0 = block_end;
  }
}

void GeoTiffRowWriter::commit() {
  State& s = *state_;
  if (s.closed) throw Error(s.path, "GeoTIFF committed twice");
  if (s.next_row != s.header.rows)
    throw Error(s.path, "GeoTIFF of " + std::to_string(s.header.rows) + " rows committed after " +
                            std::to_string(s.next_row));
  s.closed = true;
  GdalErrors errors(s.path, s.gdal_path);
  s.ds.reset();  // closing the dataset writes the directory
  if (errors.failed()) throw Error(s.path, "writing GeoTIFF failed: " + errors.last());
  if (s.gdal_path.rfind("/vsimem/", 0) == 0) {
    vsi_l_offset length = 0;
    GByte* bytes = VSIGetMemFileBuffer(s.gdal_path.c_str(), &length, FALSE);
    if (!bytes) throw Error(s.path, "GeoTIFF was not produced");
    s.out->stream().write(reinterpret_cast<const char*>(bytes), static_cast<std::streamsize>(length));
  }
  s.out->commit();
  commit_sidecar(s.path, s.gdal_path + ".aux.xml");
}

}  // namespace auvsurvey::io
