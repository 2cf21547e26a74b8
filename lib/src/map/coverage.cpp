#include "auvsurvey/map/coverage.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <ostream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/map/occupancy_map.hpp"

namespace auvsurvey::map {
namespace {

const std::string kRecordTag = "auvsurvey camera_coverage 1 ";
constexpr std::size_t kRecordBytes = 8;  // kx, ky: uint16; hits: uint32

void put(std::string& out, std::uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((value >> (8 * i)) & 0xFFu));
}

std::uint64_t get(const std::string& in, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(in[at + i])) << (8 * i);
  return v;
}

}  // namespace

void CameraCoverage::add_scan(std::vector<std::uint32_t> columns) {
  std::sort(columns.begin(), columns.end());
  columns.erase(std::unique(columns.begin(), columns.end()), columns.end());
  for (std::uint32_t c : columns) {
    std::uint32_t& n = hits_[c];
    if (n < std::numeric_limits<std::uint32_t>::max()) ++n;
  }
}

void CameraCoverage::absorb(const CameraCoverage& other, const std::function<bool(std::uint32_t)>& keep) {
  for (const auto& [column, n] : other.hits_) {
    if (!keep(column)) continue;
    std::uint32_t& mine = hits_[column];
    mine = static_cast<std::uint32_t>(std::min<std::uint64_t>(std::uint64_t{mine} + n, std::numeric_limits<std::uint32_t>::max()));
  }
}

void SurfaceHeights::absorb(const SurfaceHeights& other, const std::function<bool(std::uint64_t)>& keep) {
  for (const auto& [voxel, sum] : other.hits_) {
    if (!keep(voxel)) continue;
    Sum& mine = hits_[voxel];
    mine.n += sum.n;
    mine.offset += sum.offset;
  }
}

std::uint32_t CameraCoverage::hits(std::uint32_t column) const {
  const auto it = hits_.find(column);
  return it == hits_.end() ? 0 : it->second;
}

void CameraCoverage::write(std::ostream& out) const {
  if (!has_record_ && hits_.empty()) return;  // the loss stays visible to the next reader
  // Sorted, so that the same map gives the same bytes.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> sorted(hits_.begin(), hits_.end());
  std::sort(sorted.begin(), sorted.end());
  std::string bytes = kRecordTag + std::to_string(sorted.size()) + "\n";
  bytes.reserve(bytes.size() + kRecordBytes * sorted.size());
  for (const auto& [column, n] : sorted) {
    put(bytes, column >> 16, 2);
    put(bytes, column & 0xFFFFu, 2);
    put(bytes, n, 4);
  }
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

bool CameraCoverage::read(const std::string& bytes, std::size_t offset, const std::string& name) {
  hits_.clear();
  has_record_ = false;
  end_ = offset;
  if (offset > bytes.size() || bytes.compare(offset, kRecordTag.size(), kRecordTag) != 0) return false;
  const std::size_t count_at = offset + kRecordTag.size();
  const std::size_t eol = bytes.find('\n', count_at);
  if (eol == std::string::npos || eol - count_at > 12)
    throw Error(name, "camera-coverage record: its first line has no column count");
  const std::string digits = bytes.substr(count_at, eol - count_at);
  if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos)
    throw Error(name, "camera-coverage record: column count '" + digits + "' is not a number");
  const std::uint64_t count = std::stoull(digits);
  const std::size_t data = eol + 1;
  if ((bytes.size() - data) / kRecordBytes < count)
    throw Error(name, "camera-coverage record: " + std::to_string(bytes.size() - data) + " bytes for " +
                          std::to_string(count) + " columns (truncated)");
  end_ = data + count * kRecordBytes;
  hits_.reserve(count);
  std::uint64_t previous = 0;
  for (std::uint64_t i = 0; i < count; ++i) {
    const std::size_t at = data + i * kRecordBytes;
    const std::uint64_t column = (get(bytes, at, 2) << 16) | get(bytes, at + 2, 2);
    const std::uint64_t n = get(bytes, at + 4, 4);
    if (i > 0 && column <= previous)
      throw Error(name, "camera-coverage record: column " + std::to_string(i) + " is out of order");
    if (n == 0) throw Error(name, "camera-coverage record: column " + std::to_string(i) + " has no hits");
    previous = column;
    hits_.emplace(static_cast<std::uint32_t>(column), static_cast<std::uint32_t>(n));
  }
  has_record_ = true;
  return true;
}

namespace {
const std::string kHeightsTag = "auvsurvey surface_heights 1 ";
constexpr std::size_t kHeightBytes = 18;  // kx, ky, kz: uint16; n: uint32; sum: float64
}  // namespace

void SurfaceHeights::add(std::uint64_t voxel, double offset, Cursor& cursor) {
  if (!cursor.sum || cursor.voxel != voxel) cursor = {voxel, &hits_[voxel]};  // elements stay put as the table grows
  Sum& s = *cursor.sum;
  if (s.n == std::numeric_limits<std::uint32_t>::max()) return;
  ++s.n;
  s.offset += offset;
}

std::uint32_t SurfaceHeights::hits(std::uint64_t voxel, double& offset_sum) const {
  const auto it = hits_.find(voxel);
  if (it == hits_.end()) return 0;
  offset_sum = it->second.offset;
  return it->second.n;
}

void SurfaceHeights::write(std::ostream& out) const {
  if (hits_.empty()) return;
  std::vector<std::pair<std::uint64_t, Sum>> sorted(hits_.begin(), hits_.end());
  std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::string bytes = kHeightsTag + std::to_string(sorted.size()) + "\n";
  bytes.reserve(bytes.size() + kHeightBytes * sorted.size());
  for (const auto& [voxel, sum] : sorted) {
    put(bytes, voxel >> 32, 2);
    put(bytes, (voxel >> 16) & 0xFFFFu, 2);
    put(bytes, voxel & 0xFFFFu, 2);
    put(bytes, sum.n, 4);
    std::uint64_t bits;
    std::memcpy(&bits, &sum.offset, 8);
    put(bytes, bits, 8);
  }
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

bool SurfaceHeights::read(const std::string& bytes, std::size_t offset, const std::string& name) {
  hits_.clear();
  if (offset > bytes.size() || bytes.compare(offset, kHeightsTag.size(), kHeightsTag) != 0) return false;
  const std::size_t count_at = offset + kHeightsTag.size();
  const std::size_t eol = bytes.find('\n', count_at);
  if (eol == std::string::npos || eol - count_at > 12)
    throw Error(name, "surface-heights record: its first line has no voxel count");
  const std::string digits = bytes.substr(count_at, eol - count_at);
  if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos)
    throw Error(name, "surface-heights record: voxel count '" + digits + "' is not a number");
  const std::uint64_t count = std::stoull(digits);
  const std::size_t data = eol + 1;
  // The record ends the file: its size must match the count exactly.
  if ((bytes.size() - data) / kHeightBytes != count || (bytes.size() - data) % kHeightBytes != 0)
    throw Error(name, "surface-heights record: " + std::to_string(bytes.size() - data) + " bytes for " +
                          std::to_string(count) + " voxels (truncated or followed by other data)");
  hits_.reserve(count);
  std::uint64_t previous = 0;
  for (std::uint64_t i = 0; i < count; ++i) {
    const std::size_t at = data + i * kHeightBytes;
    const std::uint64_t voxel = (get(bytes, at, 2) << 32) | (get(bytes, at + 2, 2) << 16) | get(bytes, at + 4, 2);
    Sum s;
    s.n = static_cast<std::uint32_t>(get(bytes, at + 6, 4));
    const std::uint64_t bits = get(bytes, at + 10, 8);
    std::memcpy(&s.offset, &bits, 8);
    if (i > 0 && voxel <= previous)
      throw Error(name, "surface-heights record: voxel " + std::to_string(i) + " is out of order");
    // The mean offset lies within half a voxel of its centre: far less than a metre a hit.
    if (s.n == 0 || !std::isfinite(s.offset) || std::abs(s.offset) > 1e3 * s.n)
      throw Error(name, "surface-heights record: voxel " + std::to_string(i) + " has no hits or a bad sum");
    previous = voxel;
    hits_.emplace(voxel, s);
  }
  return true;
}

// The OccupancyMap side: which columns a camera scan hits.

void OccupancyMap::record_hits(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& sensor_origin,
                               double max_range, bool camera) {
  std::vector<std::uint32_t> columns;
  if (camera) columns.reserve(points.size());
  SurfaceHeights::Cursor run;
  for (const auto& p : points) {
    // A point beyond the range is no hit: OctoMap only clears the ray up to it.
    if (max_range > 0.0 && (p - sensor_origin).norm() > max_range) continue;
    // In float, as the scan was handed to OctoMap, so the column is the hit voxel's.
    const Eigen::Vector3d local = p - frame_.origin;
    const octomap::point3d q(static_cast<float>(local.x()), static_cast<float>(local.y()), static_cast<float>(local.z()));
    octomap::OcTreeKey key;
    if (!tree_->coordToKeyChecked(q, key)) continue;
    // Neighbouring pixels mostly share a column: add_scan counts each once anyway.
    const std::uint32_t column = CameraCoverage::column(key[0], key[1]);
    if (camera && (columns.empty() || columns.back() != column)) columns.push_back(column);
    const double centre = (static_cast<double>(key[2]) - 32768.0 + 0.5) * tree_->getResolution();
    heights_.add(SurfaceHeights::voxel(key[0], key[1], key[2]), static_cast<double>(q.z()) - centre, run);
  }
  if (camera) coverage_.add_scan(std::move(columns));
}

std::uint32_t OccupancyMap::camera_hits(double x, double y) const {
  octomap::OcTreeKey key;
  const Eigen::Vector2d local = Eigen::Vector2d(x, y) - frame_.origin.head<2>();
  if (!tree_->coordToKeyChecked(octomap::point3d(static_cast<float>(local.x()), static_cast<float>(local.y()), 0.0f), key))
    return 0;
  return coverage_.hits(CameraCoverage::column(key[0], key[1]));
}

}  // namespace auvsurvey::map
