#pragma once
// The camera half of the simulator: renders rectified stereo pairs of a
// textured terrain by ray casting (Embree), or, in the fast mode, a depth
// cloud with the stereo error model instead of images.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "auvsurvey/core/pose.hpp"
#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/pcd.hpp"
#include "auvsurvey/sensors/camera.hpp"
#include "auvsurvey/sensors/image.hpp"
#include "auvsurvey/sim/raycaster.hpp"
#include "auvsurvey/terrain/terrain.hpp"

namespace auvsurvey::sim {

struct CameraSimOptions {
  sensors::CameraModel camera;  // the paper's: 1024 x 768, 60 degrees, 0.12 m
  // Exposure is set so a flat, white seafloor seen straight down from this
  // range would read `exposure_level` of full scale.
  double exposure_range = 3.0;
  double exposure_level = 0.8;
  double attenuation = 0.0;   // water-column attenuation coefficient, 1/m
  double backscatter = 0.0;   // veiling light at infinite range, fraction of full scale
  double noise_sigma = 2.0;   // sensor noise, grey levels (of 255)
  double max_range = 50.0;    // rays longer than this see only water
  std::uint64_t seed = 1;
  void validate() const;      // throws UsageError
};

struct FastCloudOptions {
  int pixel_step = 2;          // every n-th pixel along rows and columns
  // Pixels; depth sigma = z^2 / (f b) * this. 0.2 px gives the mean error of the
  // rendered + SGBM chain (cam-sim | stereo2cloud) on synthetic reef at 3 m.
  double disparity_sigma = 0.2;
  double min_range = 0.2;
  double max_range = 10.0;
  bool require_right_view = true;  // drop points the right camera cannot see
};

struct RenderedPair {
  sensors::Image8 left, right;  // RGB
  std::size_t rays = 0, hits = 0;
};

class CameraSimulator {
 public:
  CameraSimulator(const terrain::Terrain& terrain, CameraSimOptions options);
  // `left_camera` is the left camera's pose in the world (+z looking at the
  // seafloor); the right camera sits `baseline` along its +x. `view` selects
  // the noise stream, so each view is reproducible on its own.
  RenderedPair render(const Pose& left_camera, std::size_t view) const;
  // Ray-cast depth of the left view, disturbed along each ray by the stereo
  // error model, in the world frame, VIEWPOINT = the left camera pose.
  io::PointCloud fast_cloud(const Pose& left_camera, std::size_t view, const FastCloudOptions& options) const;
  const Raycaster& raycaster() const { return raycaster_; }
  const CameraSimOptions& options() const { return options_; }

 private:
  const terrain::Terrain& terrain_;
  CameraSimOptions options_;
  Raycaster raycaster_;
};

// What writing a sequence of views produced.
struct ViewsReport {
  std::size_t views = 0;
  std::size_t rays = 0;
  std::size_t points = 0;  // fast mode: points written after downsampling
};

// Fast mode for a sequence of poses: one cloud a pose, downsampled to a
// `voxel` grid when voxel > 0 (PCL VoxelGrid), written to `output`: one .pcd
// file (or "-") for a single pose, else a folder of view-NNNN.pcd.
// Views are numbered from `first_view` (names and noise streams), so a
// sequence simulated in pieces draws the noise of one long sequence.
ViewsReport write_fast_views(const CameraSimulator& simulator, const std::vector<Pose>& poses,
                             const FastCloudOptions& options, double voxel, const std::string& output,
                             io::PcdEncoding encoding, const ProgressFn& progress = {}, std::size_t first_view = 0);

// Rendered pairs for a sequence of poses into `folder`: left-NNNN.png and
// right-NNNN.png, calibration.yml (the ideal rectified camera, in the form
// stereo2cloud reads) and poses.csv (a stereo pair table).
ViewsReport write_rendered_views(const CameraSimulator& simulator, const std::vector<Pose>& poses,
                                 const std::string& folder, const ProgressFn& progress = {},
                                 std::size_t first_view = 0);

// Camera poses from a path table (x_m, y_m, yaw_rad; auvsurvey-formats(5)):
// a downward camera held `altitude` metres above the DEM height under each
// waypoint. Waypoints off the terrain are an error naming the row.
std::vector<Pose> camera_poses_from_path(const terrain::Terrain& terrain, const io::CsvTable& path, double altitude);

// Mean and 95th percentile of the distance from each point to the mesh
// (nearest surface along the vertical and along the ray from `origin` to
// the point, whichever is shorter: a bound on the true point-to-mesh distance).
struct CloudToMeshDistance {
  std::size_t points = 0, measured = 0;
  double mean = 0.0, p95 = 0.0, max = 0.0;
};
CloudToMeshDistance cloud_to_mesh_distance(const Raycaster& raycaster, const io::PointCloud& cloud);

}  // namespace auvsurvey::sim
