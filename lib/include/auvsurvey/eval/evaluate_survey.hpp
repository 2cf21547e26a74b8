#pragma once
// mesh-eval's evaluation of a survey file against a ground-truth file, in
// one call: it reads the survey (a map, a map set, a cloud or a mesh) and the
// truth (a mesh or a DEM), and picks the evaluation the input takes:
//
// - a map set with the heightfield reconstruction: tile by tile
//   (evaluate_map_set), a DEM truth read a window at a time;
// - a map set through Poisson: the points of its one map, at once;
// - a mesh (.ply/.obj/.off): evaluate_mesh;
// - a map or a cloud (.pcd): evaluate() of its surface points.

#include <functional>
#include <string>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/eval/evaluate.hpp"
#include "auvsurvey/metrics/rugosity.hpp"

namespace auvsurvey::eval {

struct SurveyInput {
  std::string input;  // map (.bt/.ot, '-': stdin), map set (a folder with an index), cloud (.pcd) or mesh
  std::string truth;  // mesh (.ply/.obj/.off) or DEM (any GDAL raster), by content
  // Survey polygons (any OGR vector file, first layer), put into the map's
  // CRS: options.polygon, and options.area cut to their box. "" none.
  std::string area_file;
  metrics::TopSurface top = metrics::TopSurface::subvoxel;
  double occupied = 0.5;  // occupancy probability above which a voxel is surface
  // The reconstruction (aligned, clipped) to write as .ply, with the map's
  // CRS beside it; "" none.
  std::string mesh_out;
};

// Notes for the user (a DEM reprojected, a map set through Poisson), one line each.
using NoteFn = std::function<void(const std::string&)>;

// Errors name the file they come from (a stage's error, the truth or the
// input). With an area file, `options` gets its polygon and the area its
// box (what the summary reports); UsageError where it lies outside the area.
EvaluationResult evaluate_survey(const SurveyInput& input, EvaluationOptions& options, const NoteFn& note = {},
                                 const ProgressFn& progress = {});

}  // namespace auvsurvey::eval
