// camera_noise TERRAIN [ALTITUDE]: how far the 5 cm voxel heights of the
// rendered stereo chain (cam-sim's pairs, SGBM, survey's filters) and of the
// fast camera (ray-cast depth + the stereo error model at several disparity
// sigmas, pixel step 4) lie from the terrain, per 0.25 m of depth, over views
// on a 2.5 m grid 3 m in from the edges. The error is the voxel's height
// minus the DEM's under it; the same for both chains, so their scatter
// compares even where slopes inflate it. A scatter s at depth z is the
// disparity error s f b / z^2. Makefile.data camera-noise runs it; the
// figures are in cam-sim(1). CSV on stdout.
#include <auvsurvey/core/pose.hpp>
#include <auvsurvey/io/csv.hpp>
#include <auvsurvey/sensors/stereo.hpp>
#include <auvsurvey/sensors/stereo_calibration.hpp>
#include <auvsurvey/sim/camera_sim.hpp>
#include <auvsurvey/survey/survey.hpp>
#include <auvsurvey/terrain/terrain.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <string>
#include <vector>

using namespace auvsurvey;

namespace {

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
}

// Median absolute deviation as a standard deviation: the scatter without
// the mismatches' tail.
double robust_sd(const std::vector<double>& v) {
  const double m = quantile(v, 0.5);
  std::vector<double> d;
  for (double x : v) d.push_back(std::abs(x - m));
  return 1.4826 * quantile(d, 0.5);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: camera_noise TERRAIN [ALTITUDE]\n";
    return 2;
  }
  try {
    const terrain::Terrain t = terrain::load_terrain(argv[1]);
    const double altitude = argc > 2 ? std::stod(argv[2]) : 3.0;
    const sim::CameraSimOptions camera_options;
    const sim::CameraSimulator simulator(t, camera_options);
    const sensors::CameraModel& cam = camera_options.camera;
    const double fb = cam.fx * cam.baseline;
    const sensors::StereoCalibration calibration = sensors::ideal_calibration(cam);
    // survey --camera rendered's defaults (survey.hpp, survey(1)).
    const sensors::MatcherOptions matcher = survey::rendered_matcher_defaults();
    sensors::CloudOptions cloud;
    cloud.color = false;
    cloud.voxel = 0.05;
    cloud.expected_depth = altitude;
    cloud.gate_width = 0.5 * altitude;
    cloud.outlier_neighbours = 8;
    const std::vector<double> sigmas = {0.1, 0.2, 0.3};

    std::map<std::string, std::map<int, std::vector<double>>> errors;  // chain -> depth bin -> height errors
    std::size_t view = 0;
    for (double x = t.x_min() + 3.0; x <= t.x_max() - 3.0 + 1e-9; x += 2.5)
      for (double y = t.y_min() + 3.0; y <= t.y_max() - 3.0 + 1e-9; y += 2.5, ++view) {
        const Pose pose = downward_camera_pose(Eigen::Vector3d(x, y, t.height_at(x, y) + altitude), 0.3 * view);
        const Eigen::Matrix3d to_camera = pose.orientation.toRotationMatrix().transpose();
        auto add = [&](const std::string& chain, const io::PointCloud& c) {
          for (const auto& p : c.points) {
            const double ground = t.height_at(p.x(), p.y());
            if (!std::isfinite(ground)) continue;
            const double depth = (to_camera * (p - pose.position)).z();
            errors[chain][static_cast<int>(std::floor(depth * 4.0))].push_back(p.z() - ground);
          }
        };
        const sim::RenderedPair pair = simulator.render(pose, view);
        add("rendered", sensors::stereo_to_cloud(pair.left, pair.right, calibration, pose, matcher, cloud, "view").cloud);
        for (double s : sigmas) {
          sim::FastCloudOptions fast;
          fast.pixel_step = 4;
          fast.disparity_sigma = s;
          char name[32];
          std::snprintf(name, sizeof name, "fast-%.1f", s);
          add(name, sensors::voxel_downsample(simulator.fast_cloud(pose, view, fast), 0.05, "view"));
        }
      }

    io::CsvWriter csv(std::cout, {"chain", "depth_m", "voxels", "bias_m", "sd_m", "robust_sd_m", "sigma_d_px",
                                  "robust_sigma_d_px", "p95_abs_m", "p999_abs_m", "max_abs_m"});
    for (const auto& [chain, bins] : errors) {
      std::vector<double> all;
      auto row = [&](const std::string& depth_label, const std::vector<double>& e, double depth) {
        double sum = 0.0, sum2 = 0.0;
        for (double v : e) sum += v, sum2 += v * v;
        const double mean = sum / e.size(), sd = std::sqrt(std::max(0.0, sum2 / e.size() - mean * mean));
        const double rsd = robust_sd(e);
        std::vector<double> a;
        for (double v : e) a.push_back(std::abs(v));
        csv << chain << depth_label << e.size() << mean << sd << rsd;
        if (depth > 0.0) csv << sd * fb / (depth * depth) << rsd * fb / (depth * depth);
        else csv << "" << "";
        csv << quantile(a, 0.95) << quantile(a, 0.999) << quantile(a, 1.0);
        csv.end_row();
      };
      for (const auto& [bin, e] : bins) {
        all.insert(all.end(), e.begin(), e.end());
        if (e.size() < 200) continue;  // too few for a scatter
        const double depth = (bin + 0.5) / 4.0;
        row(io::format_double(depth), e, depth);
      }
      row("all", all, 0.0);
    }
  } catch (const std::exception& e) {
    std::cerr << "camera_noise: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
