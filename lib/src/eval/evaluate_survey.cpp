#include "auvsurvey/eval/evaluate_survey.hpp"

#include <memory>
#include <optional>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/stage_error.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/geodetic.hpp"
#include "auvsurvey/io/mesh.hpp"
#include "auvsurvey/io/pcd.hpp"
#include "auvsurvey/io/polygon.hpp"
#include "auvsurvey/map/map_set.hpp"
#include "auvsurvey/terrain/import.hpp"

namespace auvsurvey::eval {

EvaluationResult evaluate_survey(const SurveyInput& in, EvaluationOptions& options, const NoteFn& note,
                                 const ProgressFn& progress) {
  auto tell = [&](const std::string& line) {
    if (note) note(line);
  };
  const std::string kind = io::extension(in.input);
  // A map is read first: its CRS is the frame a DEM truth must be in. A map
  // set's index is read now, its tiles one at a time.
  std::optional<map::OccupancyMap> occupancy;
  std::optional<map::MapSet> set;
  if (map::MapSet::names_map_set(in.input))
    set.emplace(map::MapSet::open(in.input));
  else if (kind != "ply" && kind != "obj" && kind != "off" && kind != "pcd")
    occupancy.emplace(map::OccupancyMap::read(in.input));
  const std::string crs = occupancy ? occupancy->frame().crs : set ? set->index().frame.crs : "";
  if (!in.area_file.empty()) {
    options.polygon = std::make_shared<const io::PolygonArea>(io::read_polygon_area(in.area_file, crs));
    Area box{options.polygon->min, options.polygon->max};
    if (options.area) box = {box.min.cwiseMax(options.area->min), box.max.cwiseMin(options.area->max)};
    if (!(box.max.array() > box.min.array()).all()) throw UsageError("--area-file: the polygons lie outside --area");
    options.area = box;
  }
  auto named = [&](const StageError& e) { return e.in_file(display_name(e.stage() == "truth" ? in.truth : in.input)); };

  EvaluationResult result;
  bool mesh_written = false;
  const bool tiled = set && tile_local(options);
  // A DEM truth of a map set evaluated tile by tile is read a window at a
  // time; anything else is read whole.
  std::unique_ptr<terrain::DemTruth> dem;
  if (tiled) dem = terrain::DemTruth::open(in.truth, crs);
  if (tiled && dem) {
    try {
      result = evaluate_map_set(*set, in.top, in.occupied, *dem, options, in.mesh_out, progress);
    } catch (const StageError& e) {
      throw named(e);
    }
    mesh_written = !in.mesh_out.empty();
  } else {
    const terrain::TruthSurface truth_surface = terrain::import_truth_surface(in.truth, crs);
    const io::TriangleMesh& truth = truth_surface.mesh;
    validate_mesh(truth, display_name(in.truth));
    if (!truth_surface.reprojected_to.empty())
      tell(display_name(in.truth) + ": the DEM is in degrees: reprojected to " + truth_surface.reprojected_to);
    if (tiled) {
      // Tile by tile: the one map's result without holding the site's
      // reconstruction (mesh-eval(1), "Map sets").
      try {
        result = evaluate_map_set(*set, in.top, in.occupied, truth, options, in.mesh_out, progress);
      } catch (const StageError& e) {
        throw named(e);
      }
      mesh_written = !in.mesh_out.empty();
    } else if (!set && (kind == "ply" || kind == "obj" || kind == "off")) {
      const io::TriangleMesh estimate = io::read_mesh(in.input);
      validate_mesh(estimate, display_name(in.input));
      result = evaluate_mesh(estimate, truth, options, progress);
    } else {
      std::vector<Eigen::Vector3d> points;
      double spacing = -1.0;
      if (set) {
        // Poisson solves over the whole site: the points the one map of its
        // tiles would give, in its order, all at once.
        tell(display_name(in.input) + ": Poisson reconstructs the whole map set at once; only the heightfield "
             "reconstruction evaluates it tile by tile");
        points = surface_points(*set, options.area, in.top, in.occupied);
        spacing = set->index().resolution;
      } else if (kind == "pcd") {
        points = io::read_pcd(in.input).points;
        if (options.area) points = points_in_area(points, *options.area);
      } else {
        points = surface_points(*occupancy, options.area, in.top, in.occupied);
        spacing = occupancy->resolution();
      }
      try {
        result = evaluate(points, spacing, truth, options, progress);
      } catch (const StageError& e) {
        // A stage refused the data: name the file it came from.
        throw named(e);
      }
    }
  }
  if (!in.mesh_out.empty()) {
    if (!mesh_written) io::write_ply(in.mesh_out, result.reconstruction.mesh);
    if (!crs.empty()) io::write_crs_sidecar(in.mesh_out, crs);
  }
  return result;
}

}  // namespace auvsurvey::eval
