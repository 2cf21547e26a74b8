#include "auvsurvey/map/coverage.hpp"

#include <algorithm>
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
  // The record ends the file: its size must match the count exactly.
  if ((bytes.size() - data) / kRecordBytes != count || (bytes.size() - data) % kRecordBytes != 0)
    throw Error(name, "camera-coverage record: " + std::to_string(bytes.size() - data) + " bytes for " +
                          std::to_string(count) + " columns (truncated or followed by other data)");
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

// The OccupancyMap side: which columns a camera scan hits.

void OccupancyMap::record_camera_hits(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& sensor_origin,
                                      double max_range) {
  std::vector<std::uint32_t> columns;
  columns.reserve(points.size());
  for (const auto& p : points) {
    // A point beyond the range is no hit: OctoMap only clears the ray up to it.
    if (max_range > 0.0 && (p - sensor_origin).norm() > max_range) continue;
    // In float, as the scan was handed to OctoMap, so the column is the hit voxel's.
    const Eigen::Vector3d local = p - frame_.origin;
    octomap::OcTreeKey key;
    if (!tree_->coordToKeyChecked(octomap::point3d(static_cast<float>(local.x()), static_cast<float>(local.y()),
                                                   static_cast<float>(local.z())),
                                  key))
      continue;
    columns.push_back(CameraCoverage::column(key[0], key[1]));
  }
  coverage_.add_scan(std::move(columns));
}

std::uint32_t OccupancyMap::camera_hits(double x, double y) const {
  octomap::OcTreeKey key;
  const Eigen::Vector2d local = Eigen::Vector2d(x, y) - frame_.origin.head<2>();
  if (!tree_->coordToKeyChecked(octomap::point3d(static_cast<float>(local.x()), static_cast<float>(local.y()), 0.0f), key))
    return 0;
  return coverage_.hits(CameraCoverage::column(key[0], key[1]));
}

}  // namespace auvsurvey::map
