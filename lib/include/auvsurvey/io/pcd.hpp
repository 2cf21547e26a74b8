#pragma once
// PCD (Point Cloud Data, PCL's format, v0.7) read and written here, with
// liblzf for binary_compressed (PCL's own LZF is liblzf's), rather than by
// handing a file to PCL: PCL 1.13 crashes on an empty PCD or one without fields,
// and allocates whatever POINTS x SIZE claims. Every header is checked against
// the bytes actually present before anything is allocated.
//
// Coordinates are read as doubles whatever their stored type (F4, F8 or
// integers), so georeferenced clouds keep their precision when written as F8.
// The VIEWPOINT header line carries the sensor pose (position and orientation
// as a quaternion), the origin from which rays are cast into a map.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace auvsurvey::io {

// The stereo camera that made a cloud, when its writer knew it (cam-sim,
// stereo2cloud): a header comment that stock PCD readers skip,
//   # auvsurvey-stereo focal_px F baseline_m B [disparity_sigma_px S]
// for oct-insert's stereo sensor model.
struct StereoSource {
  double focal_px = 0.0;             // rectified focal length, pixels
  double baseline_m = 0.0;           // metres
  double disparity_sigma_px = -1.0;  // the disparity error; < 0: not known
};

struct PointCloud {
  std::vector<Eigen::Vector3d> points;
  // Packed 0x00RRGGBB per point, empty when the cloud has none (read from an
  // rgb or rgba field; written as PCL's rgba, TYPE U, opaque).
  std::vector<std::uint32_t> rgb;
  Eigen::Vector3d viewpoint_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond viewpoint_orientation = Eigen::Quaterniond::Identity();
  // False when the file had no VIEWPOINT line; a sensor origin must then be given.
  bool has_viewpoint = false;
  std::optional<StereoSource> stereo;
  // Points dropped on reading because x, y or z was NaN (PCL's "no return").
  std::size_t dropped_nan = 0;
};

enum class PcdEncoding { ascii, binary, binary_compressed };

// Limits that keep a hostile header from making the reader allocate without bound.
struct PcdLimits {
  std::uint64_t max_points = std::uint64_t{1} << 31;
  std::size_t max_fields = 256;
  std::size_t max_header_bytes = 1 << 20;
};

// Parses a whole PCD file held in `bytes`; `name` is used in messages.
// NaN coordinates drop the point (counted in dropped_nan); an infinite one is an error.
PointCloud parse_pcd(const std::string& bytes, const std::string& name, const PcdLimits& limits = {});
PointCloud read_pcd(const std::string& path, const PcdLimits& limits = {});

// x y z are written as F4 when every coordinate fits float's precision to
// 1 mm (|v| < 8192 m), as F8 otherwise.
void write_pcd(std::ostream& out, const PointCloud& cloud, PcdEncoding encoding = PcdEncoding::binary);
// Atomic: the target is replaced only when the whole file was written.
void write_pcd_file(const std::string& path, const PointCloud& cloud,
                    PcdEncoding encoding = PcdEncoding::binary);

PcdEncoding parse_pcd_encoding(const std::string& text);  // "ascii", "binary", "binary_compressed"

}  // namespace auvsurvey::io
