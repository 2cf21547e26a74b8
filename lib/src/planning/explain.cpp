#include <ostream>
#include <string>

#include "adaptive_detail.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/io/csv.hpp"

namespace auvsurvey::planning {

using detail::kNaN;

std::string describe(Method method, const AdaptiveOptions& o) {
  auto num = [](double v) { return human_number(v); };
  std::string text = std::string(method_name(method));
  if (method == Method::proposed)
    text += " rank=" + std::string(o.rank_rugosity == RankRugosity::frontier ? "frontier" : "beyond") +
            " rank_distance_m=" + num(o.rank_distance_m) +
            " rank_tolerance=" + (o.rank_tolerance ? num(*o.rank_tolerance) : std::string("auto")) + " alpha=" + num(o.alpha) + " beta=" + num(o.beta) +
            " gain=" + (o.gain.method == metrics::GainMethod::exact ? "exact" : "footprint") +
            " stride=" + std::to_string(o.gain.stride);
  text += " cell_m=" + num(o.cell) + " rugosity_window_m=" + num(o.rugosity_window_m) +
          " top=" + (o.rugosity_top == metrics::TopSurface::subvoxel ? "subvoxel" : "voxel") +
          " segment_m=" + num(o.segment_m) + " min_cluster=" + std::to_string(o.min_cluster_cells) +
          " lanes=" + (o.lanes ? "on" : "off") + " loops=" + (o.avoid_loops ? "avoid" : "allow") +
          " update_period_m=" + num(o.update_period_m) +
          " turn_radius_m=" + num(o.turn_radius) + " altitude_m=" + num(o.altitude);
  return text;
}

void write_explain(std::ostream& out, const ReplanStep& step, const VehiclePose& pose) {
  io::CsvWriter csv(out, {"x_m", "y_m", "kind", "cluster", "rank", "rugosity", "path_length_m", "cells",
                          "astar_length_m", "gain_term_m", "gain_sum_nats", "cost", "paper_cost", "variant"},
                    io::Digits::short15);
  auto blanks = [&](int count) {
    for (int i = 0; i < count; ++i) csv << kNaN;
  };
  csv << pose.x << pose.y << "vehicle";
  blanks(10);
  // An automatic rank tolerance changes with the map: the value this step used.
  csv << (step.rank_tolerance_auto ? step.variant + " rank_tolerance_used=" + human_number(step.rank_tolerance)
                                   : step.variant);
  csv.end_row();
  const metrics::Lattice& g = step.lattice;
  for (const FrontierCluster& c : step.clusters)
    for (std::size_t k : c.cells) {
      csv << g.x_of(k % g.nx) << g.y_of(k / g.nx) << "frontier" << c.id << c.rank << c.rugosity << c.path_length_m
          << c.cells.size();
      blanks(6);
      csv.end_row();
    }
  for (std::size_t r = 0; r < step.clusters.size(); ++r) {
    const FrontierCluster& c = step.clusters[r];
    const bool chosen = step.chosen && *step.chosen == r;
    csv << c.goal.x() << c.goal.y() << (chosen ? "chosen_goal" : "goal") << c.id << c.rank << c.rugosity
        << c.path_length_m << c.cells.size();
    if (chosen && !step.seeded) {
      csv << step.grid_path.length_m << step.grid_path.gain_term << step.gain_sum_nats << step.grid_path.cost
          << step.paper_cost;
    } else {
      blanks(5);
    }
    csv << "";
    csv.end_row();
  }
}

}  // namespace auvsurvey::planning
