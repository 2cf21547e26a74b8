#include "auvsurvey/planning/adaptive.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <random>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/path.hpp"
#include "auvsurvey/planning/path_quality.hpp"

using namespace auvsurvey;
using namespace auvsurvey::planning;
using metrics::ColumnState;

namespace {

constexpr double kSqrt2 = 1.4142135623730951;

// A lattice of unit cells, all inside the area.
metrics::Lattice unit_lattice(std::size_t nx, std::size_t ny) {
  metrics::Lattice g;
  g.cell = 1.0;
  g.nx = nx;
  g.ny = ny;
  return g;
}

// A state grid from rows of characters, north row first: 'o' observed,
// 'u' uncertain, '.' unknown.
std::vector<ColumnState> states(const std::vector<std::string>& rows) {
  const std::size_t ny = rows.size(), nx = rows[0].size();
  std::vector<ColumnState> s(nx * ny);
  for (std::size_t r = 0; r < ny; ++r)
    for (std::size_t i = 0; i < nx; ++i) {
      const char c = rows[r][i];
      s[(ny - 1 - r) * nx + i] = c == 'o' ? ColumnState::observed : c == 'u' ? ColumnState::uncertain : ColumnState::unknown;
    }
  return s;
}

// Brute force for the A* tests: Dijkstra over every cell with every gain
// known up front, the same edge costs.
double dijkstra_cost(const metrics::Lattice& g, const std::vector<unsigned char>& inside, std::size_t start,
                     std::size_t goal, double alpha, double beta, const std::vector<double>& gain) {
  const std::size_t n = g.size();
  std::vector<double> d(n, std::numeric_limits<double>::infinity());
  using E = std::pair<double, std::size_t>;
  std::priority_queue<E, std::vector<E>, std::greater<E>> q;
  d[start] = 0.0;
  q.emplace(0.0, start);
  while (!q.empty()) {
    const auto [du, u] = q.top();
    q.pop();
    if (du > d[u]) continue;
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        if (!di && !dj) continue;
        const long long i = static_cast<long long>(u % g.nx) + di, j = static_cast<long long>(u / g.nx) + dj;
        if (i < 0 || j < 0 || i >= static_cast<long long>(g.nx) || j >= static_cast<long long>(g.ny)) continue;
        const std::size_t v = static_cast<std::size_t>(j) * g.nx + static_cast<std::size_t>(i);
        if (!inside[v]) continue;
        const double len = (di && dj) ? g.cell * kSqrt2 : g.cell;
        const double c = du + len * (alpha + beta * (1.0 - gain[v]));
        if (c < d[v]) {
          d[v] = c;
          q.emplace(c, v);
        }
      }
  }
  return d[goal];
}

// Camera scans (one hit a column, from 2 m above each 1 m tile) of z = f(x, y)
// over [x0, x1) x [y0, y1), or sonar scans of it (a prior: uncertain columns).
void add_surface(map::OccupancyMap& m, const std::function<double(double, double)>& f, double x0, double y0,
                 double x1, double y1, const map::SensorModel& model) {
  const double res = m.resolution();
  for (double ty = y0; ty < y1 - 1e-9; ty += 1.0)
    for (double tx = x0; tx < x1 - 1e-9; tx += 1.0) {
      std::vector<Eigen::Vector3d> pts;
      double top = -1e9;
      for (double y = ty + 0.5 * res; y < std::min(ty + 1.0, y1); y += res)
        for (double x = tx + 0.5 * res; x < std::min(tx + 1.0, x1); x += res) {
          pts.emplace_back(x, y, f(x, y));
          top = std::max(top, f(x, y));
        }
      m.insert_scan(pts, Eigen::Vector3d(tx + 0.5, ty + 0.5, top + 2.0), model);
    }
}

double flat(double, double) { return 0.05; }
double rough(double x, double y) { return 0.05 + 0.3 * std::sin(7.0 * x) * std::cos(5.0 * y); }

AdaptiveOptions small_options(double x_max, double y_max) {
  AdaptiveOptions o;
  o.area = {{0.0, 0.0}, {x_max, y_max}};
  o.cell = 0.5;
  o.rugosity_window_m = 1.0;
  o.gain.stride = 32;  // 32 x 24 rays: enough for the tests, and fast
  o.turn_radius = 0.0;
  return o;
}

std::string path_bytes(const Path& p) {
  std::ostringstream s;
  io::write_path(s, p);
  return s.str();
}

}  // namespace

TEST(Frontiers, HandMadeMapGivesExactlyTheBoundaryCells) {
  // A 3 x 2 observed block in a 6 x 5 grid: every observed cell touches an
  // unobserved 4-neighbour except none (the block is two rows thick).
  const auto s = states({"......",
                         ".ooo..",
                         ".ooo..",
                         ".ooou.",
                         "......"});
  const auto g = unit_lattice(6, 5);
  const std::vector<unsigned char> inside(g.size(), 1);
  const auto clusters = find_frontiers(g, inside, s, 1);
  ASSERT_EQ(clusters.size(), 1u);
  // Rows j = 1..3 (south to north), columns 1..3: all on the boundary except (2, 2).
  const std::vector<std::size_t> expected = {7, 8, 9, 13, 15, 19, 20, 21};
  EXPECT_EQ(clusters[0].cells, expected);
  // Centroid (2, 2) is not a frontier cell; nearest at distance 1: (2,1)=8,
  // (1,2)=13, (3,2)=15, (2,3)=20; the lowest index wins.
  EXPECT_EQ(clusters[0].goal_cell, 8u);
  EXPECT_DOUBLE_EQ(clusters[0].goal.x(), 2.5);
  EXPECT_DOUBLE_EQ(clusters[0].goal.y(), 1.5);
}

TEST(Frontiers, AreaEdgeIsNoFrontierAndUncertainCountsAsUnobserved) {
  // Observed everywhere but one uncertain (sonar-only) cell at (4, 1).
  const auto s = states({"ooooo",
                         "ooooo",
                         "oooou",
                         "ooooo"});
  const auto g = unit_lattice(5, 4);
  std::vector<unsigned char> inside(g.size(), 1);
  const auto clusters = find_frontiers(g, inside, s, 1);
  ASSERT_EQ(clusters.size(), 1u);
  EXPECT_EQ(clusters[0].cells, (std::vector<std::size_t>{4, 8, 14}));
  // Take the uncertain cell out of the area: nothing is left.
  inside[9] = 0;
  EXPECT_TRUE(find_frontiers(g, inside, s, 1).empty());
}

TEST(Frontiers, ClustersAreEightConnectedAndSmallOnesDropped) {
  const auto s = states({"ooo..oo",
                         "ooo..o.",
                         "......."});
  const auto g = unit_lattice(7, 3);
  const std::vector<unsigned char> inside(g.size(), 1);
  auto clusters = find_frontiers(g, inside, s, 1);
  ASSERT_EQ(clusters.size(), 2u);
  EXPECT_EQ(clusters[0].cells.size(), 4u);
  // (0, 2) and (1, 2) touch only observed cells and the grid's edge.
  EXPECT_EQ(clusters[0].cells, (std::vector<std::size_t>{7, 8, 9, 16}));
  EXPECT_EQ(clusters[1].cells, (std::vector<std::size_t>{12, 19, 20}));  // (5,1), (5,2), (6,2): 8-connected
  EXPECT_EQ(clusters[0].id, 0u);
  EXPECT_EQ(clusters[1].id, 1u);
  clusters = find_frontiers(g, inside, s, 4);
  ASSERT_EQ(clusters.size(), 1u);
  EXPECT_EQ(clusters[0].cells.size(), 4u);
}

TEST(AStar, OptimalAgainstDijkstraOnRandomGrids) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t nx = 3 + rng() % 8, ny = 3 + rng() % 8;
    auto g = unit_lattice(nx, ny);
    g.cell = 0.5;
    std::vector<unsigned char> inside(g.size(), 1);
    for (auto& c : inside) c = u(rng) < 0.15 ? 0 : 1;  // holes (the search must route around)
    std::vector<double> gain(g.size());
    for (auto& v : gain) v = u(rng);
    const std::size_t start = rng() % g.size(), goal = rng() % g.size();
    inside[start] = inside[goal] = 1;
    const double alpha = 0.1 + u(rng), beta = 3.0 * u(rng);
    std::vector<int> calls(g.size(), 0);
    const GridPath p = astar(g, inside, start, goal, alpha, beta, [&](std::size_t k) {
      ++calls[k];
      return gain[k];
    });
    const double best = dijkstra_cost(g, inside, start, goal, alpha, beta, gain);
    if (!std::isfinite(best)) {
      EXPECT_TRUE(p.cells.empty());
      continue;
    }
    ASSERT_FALSE(p.cells.empty());
    EXPECT_NEAR(p.cost, best, 1e-9 * (1.0 + best)) << "trial " << trial;
    // The reported cost is the cost of the returned cells.
    double cost = 0.0, length = 0.0;
    for (std::size_t s = 1; s < p.cells.size(); ++s) {
      const std::size_t a = p.cells[s - 1], b = p.cells[s];
      const long long di = std::llabs(static_cast<long long>(a % nx) - static_cast<long long>(b % nx));
      const long long dj = std::llabs(static_cast<long long>(a / nx) - static_cast<long long>(b / nx));
      ASSERT_TRUE(di <= 1 && dj <= 1 && (di || dj) && inside[b]);
      const double len = (di && dj) ? g.cell * kSqrt2 : g.cell;
      length += len;
      cost += len * (alpha + beta * (1.0 - gain[b]));
    }
    EXPECT_NEAR(cost, p.cost, 1e-9 * (1.0 + cost));
    EXPECT_NEAR(length, p.length_m, 1e-9);
    EXPECT_EQ(p.cells.front(), start);
    EXPECT_EQ(p.cells.back(), goal);
    // Each gain at most once, never at the start.
    for (std::size_t k = 0; k < g.size(); ++k) EXPECT_LE(calls[k], 1);
    EXPECT_EQ(calls[start], 0);
  }
}

TEST(AStar, BetaZeroIsTheShortestPathAndEvaluatesNoGain) {
  auto g = unit_lattice(20, 15);
  const std::vector<unsigned char> inside(g.size(), 1);
  int calls = 0;
  const GridPath p = astar(g, inside, 0, 14 * 20 + 19, 1.0, 0.0, [&](std::size_t) {
    ++calls;
    return 0.5;
  });
  EXPECT_EQ(calls, 0);
  EXPECT_NEAR(p.length_m, 14 * kSqrt2 + 5, 1e-9);  // octile distance of (19, 14)
  EXPECT_NEAR(p.cost, p.length_m, 1e-9);
}

TEST(AStar, EvaluatesGainOnlyNearTheSearch) {
  // Open water of full gain: the heuristic is exact and the search pops
  // little more than the straight line.
  auto g = unit_lattice(200, 200);
  const std::vector<unsigned char> inside(g.size(), 1);
  const GridPath p = astar(g, inside, 100 * 200 + 10, 100 * 200 + 190, 1.0, 1.0, [](std::size_t) { return 1.0; });
  EXPECT_NEAR(p.length_m, 180.0, 1e-9);
  EXPECT_LT(p.gain_evaluations, 2000u);  // of 40000 cells
}

TEST(AStar, PrefersHighGainDetour) {
  // A wall of no gain across the straight line, with a gap of full gain two
  // cells off it: beta large takes the gap, beta 0 flies straight.
  auto g = unit_lattice(11, 7);
  const std::vector<unsigned char> inside(g.size(), 1);
  std::vector<double> gain(g.size(), 1.0);
  for (std::size_t j = 0; j < 7; ++j)
    if (j != 5) gain[j * 11 + 5] = 0.0;
  const std::size_t start = 3 * 11 + 0, goal = 3 * 11 + 10;
  auto fraction = [&](std::size_t k) { return gain[k]; };
  const GridPath straight = astar(g, inside, start, goal, 1.0, 0.0, fraction);
  EXPECT_NEAR(straight.length_m, 10.0, 1e-9);
  const GridPath detour = astar(g, inside, start, goal, 1.0, 5.0, fraction);
  EXPECT_GT(detour.length_m, 10.0);
  bool through_gap = false;
  for (std::size_t k : detour.cells) through_gap |= k == 5 * 11 + 5;
  EXPECT_TRUE(through_gap);
}

TEST(Replan, EmptyMapSeedsTheFrontierAtTheStart) {
  const map::OccupancyMap m(0.1);
  AdaptiveOptions o = small_options(10.0, 8.0);
  o.unknown_surface_z = -2.0;
  const ReplanStep step = replan(m, {3.2, 4.1, 0.5}, Method::proposed, o);
  EXPECT_TRUE(step.seeded);
  EXPECT_FALSE(step.done);
  ASSERT_GE(step.path.size(), 2u);
  EXPECT_DOUBLE_EQ(step.path[0].position.x(), 3.2);
  EXPECT_DOUBLE_EQ(step.path[0].position.y(), 4.1);
  // Straight ahead at 0.5 rad until the east edge, 6.8 / cos 0.5 = 7.75 m on.
  EXPECT_NEAR(step.path.back().s, 6.8 / std::cos(0.5), 1e-4);
  EXPECT_NEAR(step.path.back().position.x(), 10.0, 1e-4);
  for (const auto& w : step.path) {
    EXPECT_DOUBLE_EQ(w.position.z(), -2.0 + 3.0);
    EXPECT_NEAR(w.yaw, 0.5, 1e-12);
  }
  ASSERT_EQ(step.clusters.size(), 1u);
  // Facing the edge it stays where it is.
  const ReplanStep stuck = replan(m, {10.0, 4.0, 0.0}, Method::proposed, o);
  ASSERT_EQ(stuck.path.size(), 1u);
  EXPECT_DOUBLE_EQ(stuck.path[0].position.x(), 10.0);
}

namespace {

// A 12 x 4 m site at 0.1 m: the camera has seen x in [4, 8); sonar saw the
// rest, with the `left` surface at x < 4 and the `right` one at x >= 8.
map::OccupancyMap strip_site(double (*left)(double, double), double (*right)(double, double)) {
  map::OccupancyMap m(0.1);
  add_surface(m, left, 0.0, 0.0, 4.0, 4.0, map::SensorModel::sonar());
  add_surface(m, right, 8.0, 0.0, 12.0, 4.0, map::SensorModel::sonar());
  add_surface(m, flat, 4.0, 0.0, 8.0, 4.0, map::SensorModel::camera());
  return m;
}

const FrontierCluster& chosen(const ReplanStep& s) { return s.clusters.at(s.chosen.value()); }

}  // namespace

TEST(Replan, ProposedPrefersTheRougherFrontierAndFbTheNearest) {
  const AdaptiveOptions o = small_options(12.0, 4.0);
  const VehiclePose near_right{6.6, 2.0, 0.0};  // 2.6 m from the left edge of the strip, 1.4 m from the right one
  for (int mirrored = 0; mirrored < 2; ++mirrored) {
    const map::OccupancyMap m = mirrored ? strip_site(flat, rough) : strip_site(rough, flat);
    const VehiclePose pose = mirrored ? VehiclePose{5.4, 2.0, 0.0} : near_right;
    const ReplanStep proposed = replan(m, pose, Method::proposed, o);
    ASSERT_FALSE(proposed.done);
    ASSERT_GE(proposed.clusters.size(), 2u);
    // The rough side: left of the strip unless mirrored.
    EXPECT_EQ(chosen(proposed).goal.x() < 6.0, !mirrored) << "goal x " << chosen(proposed).goal.x();
    EXPECT_GT(proposed.clusters[0].rugosity, proposed.clusters[1].rugosity);
    // FB: the nearer side, which is the flat one.
    const ReplanStep fb = replan(m, pose, Method::fb, o);
    EXPECT_EQ(chosen(fb).goal.x() < 6.0, static_cast<bool>(mirrored));
    EXPECT_LE(fb.clusters[0].path_length_m, fb.clusters[1].path_length_m);
  }
}

TEST(Replan, EqualRugosityFallsBackToPathLength) {
  const map::OccupancyMap m = strip_site(flat, flat);
  const AdaptiveOptions o = small_options(12.0, 4.0);
  const ReplanStep s = replan(m, {6.6, 2.0, 0.0}, Method::proposed, o);
  ASSERT_GE(s.clusters.size(), 2u);
  EXPECT_GT(chosen(s).goal.x(), 6.0);  // the nearer, right edge of the strip
}

TEST(Replan, RugositiesWithinTheRankToleranceAreTiesTakenNearestFirst) {
  const map::OccupancyMap m = strip_site(rough, flat);
  AdaptiveOptions o = small_options(12.0, 4.0);
  const VehiclePose pose{6.6, 2.0, 0.0};  // nearer the strip's flat, right side
  const ReplanStep exact = replan(m, pose, Method::proposed, o);
  ASSERT_GE(exact.clusters.size(), 2u);
  EXPECT_LT(chosen(exact).goal.x(), 6.0);  // the rough side, farther
  EXPECT_EQ(exact.rank_tolerance, 0.0);
  // The best segment's rugosity over the nearest right-side one's.
  double right = -1.0;
  for (const FrontierCluster& c : exact.clusters)
    if (c.goal.x() > 6.0) right = std::max(right, c.rugosity);
  const double gap = exact.clusters[0].rugosity - right;
  ASSERT_GT(gap, 1e-3);
  // A tolerance under the gap keeps the rough side first; one over it makes
  // the two sides a tie, and the nearer one goes first.
  o.rank_tolerance = 0.5 * gap;
  EXPECT_LT(chosen(replan(m, pose, Method::proposed, o)).goal.x(), 6.0);
  o.rank_tolerance = 1.5 * gap;
  const ReplanStep tied = replan(m, pose, Method::proposed, o);
  EXPECT_GT(chosen(tied).goal.x(), 6.0);
  EXPECT_EQ(tied.rank_tolerance, 1.5 * gap);
  // Every segment stays ranked, once.
  EXPECT_EQ(tied.clusters.size(), exact.clusters.size());
  for (std::size_t r = 0; r < tied.clusters.size(); ++r) EXPECT_EQ(tied.clusters[r].rank, r);
  // auto: flat ground's scatter, which names itself in the variant.
  o.rank_tolerance = std::nullopt;
  const ReplanStep automatic = replan(m, pose, Method::proposed, o);
  EXPECT_GE(automatic.rank_tolerance, 0.0);
  EXPECT_NE(automatic.variant.find(" rank_tolerance=auto "), std::string::npos);
  EXPECT_EQ(parse_rank_tolerance("auto"), std::nullopt);
  EXPECT_EQ(parse_rank_tolerance("0.02"), 0.02);
  for (const char* bad : {"", "-0.1", "nan", "inf", "0.1x", "automatic"})
    EXPECT_THROW(parse_rank_tolerance(bad), UsageError) << bad;
}

TEST(Replan, PathStaysInsideAtAltitudeAndIsCutAtThePeriod) {
  const map::OccupancyMap m = strip_site(rough, flat);
  AdaptiveOptions o = small_options(12.0, 4.0);
  o.update_period_m = 1.5;
  o.turn_radius = 0.5;
  o.step = 0.25;
  const ReplanStep s = replan(m, {7.5, 0.3, M_PI / 2}, Method::proposed, o);
  ASSERT_GE(s.path.size(), 2u);
  EXPECT_NEAR(s.path.back().s, std::min(1.5, s.smoothed_length_m), 1e-9);
  EXPECT_GE(s.smoothed_length_m, s.polyline_length_m - 1e-9);
  EXPECT_DOUBLE_EQ(s.path.front().position.x(), 7.5);
  for (std::size_t k = 0; k < s.path.size(); ++k) {
    const auto& w = s.path[k];
    EXPECT_GE(w.position.x(), 0.0);
    EXPECT_LE(w.position.x(), 12.0);
    EXPECT_GE(w.position.y(), 0.0);
    EXPECT_LE(w.position.y(), 4.0);
    if (k > 0) {
      EXPECT_GE(w.s, s.path[k - 1].s);
      EXPECT_LE((w.position.head<2>() - s.path[k - 1].position.head<2>()).norm(), 0.25 + 1e-9);
    }
    // The flat strip and the flat/rough prior top out at 0.35 m: z is 3 m above
    // the highest voxel centre near the waypoint.
    EXPECT_GT(w.position.z(), 3.0);
    EXPECT_LT(w.position.z(), 3.4);
  }
}

TEST(Replan, FullyObservedMapIsDone) {
  map::OccupancyMap m(0.1);
  add_surface(m, flat, 0.0, 0.0, 6.0, 4.0, map::SensorModel::camera());
  const AdaptiveOptions o = small_options(6.0, 4.0);
  for (Method method : {Method::proposed, Method::fb}) {
    const ReplanStep s = replan(m, {3.0, 2.0, 0.0}, method, o);
    EXPECT_TRUE(s.done);
    EXPECT_TRUE(s.path.empty());
    EXPECT_TRUE(s.clusters.empty());
    EXPECT_FALSE(s.reason.empty());
  }
}

TEST(Replan, DeterministicAndGainOnlyWherePopped) {
  const map::OccupancyMap m = strip_site(rough, flat);
  AdaptiveOptions o = small_options(12.0, 4.0);
  o.gain.method = metrics::GainMethod::exact;
  const ReplanStep a = replan(m, {7.0, 2.0, 0.0}, Method::proposed, o);
  const ReplanStep b = replan(m, {7.0, 2.0, 0.0}, Method::proposed, o);
  EXPECT_EQ(path_bytes(a.path), path_bytes(b.path));
  std::ostringstream ea, eb;
  write_explain(ea, a, {7.0, 2.0, 0.0});
  write_explain(eb, b, {7.0, 2.0, 0.0});
  EXPECT_EQ(ea.str(), eb.str());
  EXPECT_GT(a.grid_path.gain_evaluations, 0u);
  EXPECT_LT(a.grid_path.gain_evaluations, a.lattice.size());
  // A memo carries the gains: the second step ray casts nothing new.
  GainMemo memo;
  replan(m, {7.0, 2.0, 0.0}, Method::proposed, o, &memo);
  const std::size_t stored = memo.size();
  EXPECT_EQ(stored, a.views_cast);
  // Views every metre serve the 0.5 m cells: fewer views than cells asked for.
  EXPECT_LT(a.views_cast, a.grid_path.gain_evaluations);
  EXPECT_GT(a.views_cast, 0u);
  const ReplanStep c = replan(m, {7.0, 2.0, 0.0}, Method::proposed, o, &memo);
  EXPECT_EQ(memo.size(), stored);
  EXPECT_EQ(path_bytes(c.path), path_bytes(a.path));
  memo.invalidate({0.0, 0.0}, {1.0, 1.0}, o.gain.max_range);
  EXPECT_EQ(memo.size(), 0u);  // every view lies within max_range (10 m) of the box
}

// The memo learns what changed from the map: gains whose views reach a
// changed brick go, the others stay, and a step with the memo is a step
// without one.
TEST(GainMemo, FollowsTheMapsChanges) {
  map::OccupancyMap m(0.1);
  GainMemo memo;
  memo.store(1.0, 1.0, 3.0, 0.5);
  memo.follow(m, 2.0);  // a map it did not follow: nothing it holds is known to be of it
  EXPECT_EQ(memo.size(), 0u);
  memo.store(1.0, 1.0, 3.0, 0.5);
  memo.store(20.0, 1.0, 3.0, 0.25);
  memo.follow(m, 2.0);
  EXPECT_EQ(memo.size(), 2u);  // nothing changed
  // A patch of floor under the first view: its gain goes, the far one stays.
  add_surface(m, flat, 0.0, 0.0, 2.0, 2.0, map::SensorModel::camera());
  memo.follow(m, 2.0);
  EXPECT_FALSE(memo.find(1.0, 1.0, 3.0));
  ASSERT_TRUE(memo.find(20.0, 1.0, 3.0));
  EXPECT_EQ(*memo.find(20.0, 1.0, 3.0), 0.25);
  // Moved, the map is the same map; another map holds none of these gains.
  map::OccupancyMap moved = std::move(m);
  memo.follow(moved, 2.0);
  EXPECT_EQ(memo.size(), 1u);
  const map::OccupancyMap other(0.1);
  memo.follow(other, 2.0);
  EXPECT_EQ(memo.size(), 0u);

  // replan with a memo across a change of the map plans as replan afresh.
  map::OccupancyMap site = strip_site(rough, flat);
  AdaptiveOptions o = small_options(12.0, 4.0);
  o.gain.method = metrics::GainMethod::exact;
  GainMemo warm;
  replan(site, {7.0, 2.0, 0.0}, Method::proposed, o, &warm);
  const std::size_t before = warm.size();
  ASSERT_GT(before, 0u);
  // The camera sees the rough west strip, above where the sonar put it.
  add_surface(site, rough, 0.0, 0.0, 4.0, 4.0, map::SensorModel::camera());
  const ReplanStep with = replan(site, {7.0, 2.0, 0.0}, Method::proposed, o, &warm);
  EXPECT_GT(with.views_cast, 0u);  // the memo dropped what the change reached
  const ReplanStep fresh = replan(site, {7.0, 2.0, 0.0}, Method::proposed, o);
  EXPECT_EQ(path_bytes(with.path), path_bytes(fresh.path));
  std::ostringstream ew, ef;
  write_explain(ew, with, {7.0, 2.0, 0.0});
  write_explain(ef, fresh, {7.0, 2.0, 0.0});
  EXPECT_EQ(ew.str(), ef.str());
}

TEST(Replan, ExplainListsClustersGoalsAndCostTerms) {
  const map::OccupancyMap m = strip_site(rough, flat);
  const AdaptiveOptions o = small_options(12.0, 4.0);
  const ReplanStep s = replan(m, {7.0, 2.0, 0.0}, Method::proposed, o);
  std::ostringstream out;
  write_explain(out, s, {7.0, 2.0, 0.0});
  const io::CsvTable t = io::CsvTable::parse(out.str(), "explain.csv");
  std::size_t frontier = 0, goals = 0, chosen_rows = 0;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const std::string kind(t.field(r, t.column("kind")));
    frontier += kind == "frontier";
    goals += kind == "goal";
    if (kind == "chosen_goal") {
      ++chosen_rows;
      EXPECT_NEAR(t.number(r, t.column("cost")), s.grid_path.cost, 1e-9);
      EXPECT_EQ(t.number(r, t.column("rank")), 0.0);
    }
  }
  std::size_t cells = 0;
  for (const auto& c : s.clusters) cells += c.cells.size();
  EXPECT_EQ(frontier, cells);
  EXPECT_EQ(goals + 1, s.clusters.size());
  EXPECT_EQ(chosen_rows, 1u);
}

TEST(Replan, ClearErrors) {
  const map::OccupancyMap m = strip_site(rough, flat);
  AdaptiveOptions o = small_options(12.0, 4.0);
  EXPECT_THROW(replan(m, {13.0, 2.0, 0.0}, Method::proposed, o), UsageError);  // start outside
  AdaptiveOptions far = o;
  far.area = {{100.0, 100.0}, {120.0, 110.0}};
  EXPECT_THROW(replan(m, {110.0, 105.0, 0.0}, Method::proposed, far), Error);  // area off the map
  for (auto bad : std::vector<std::function<void(AdaptiveOptions&)>>{
           [](AdaptiveOptions& a) { a.alpha = 0.0; }, [](AdaptiveOptions& a) { a.beta = -1.0; },
           [](AdaptiveOptions& a) { a.update_period_m = 0.0; }, [](AdaptiveOptions& a) { a.altitude = -3.0; },
           [](AdaptiveOptions& a) { a.cell = 0.0; }, [](AdaptiveOptions& a) { a.step = 0.0; },
           [](AdaptiveOptions& a) { a.rugosity_window_m = 0.0; }, [](AdaptiveOptions& a) { a.turn_radius = -1.0; },
           [](AdaptiveOptions& a) { a.alpha = std::numeric_limits<double>::infinity(); }}) {
    AdaptiveOptions b = o;
    bad(b);
    EXPECT_THROW(replan(m, {7.0, 2.0, 0.0}, Method::proposed, b), UsageError);
  }
}

TEST(Replan, FootprintGainIsTheDefaultAndCastsNoRay) {
  const map::OccupancyMap m = strip_site(rough, flat);
  const AdaptiveOptions o = small_options(12.0, 4.0);
  EXPECT_EQ(o.gain.method, metrics::GainMethod::footprint);
  const ReplanStep s = replan(m, {7.0, 2.0, 0.0}, Method::proposed, o);
  EXPECT_EQ(s.views_cast, 0u);
  EXPECT_GT(s.grid_path.gain_evaluations, 0u);
  ASSERT_FALSE(s.grid_path.cells.empty());
  // Cells in the camera-surveyed strip have lost gain; the unobserved ones keep most.
  for (std::size_t k = 1; k < s.grid_path.cells.size(); ++k) {
    const double g = s.grid_path.gain_fractions[k];
    EXPECT_GE(g, 0.0);
    EXPECT_LE(g, 1.0);
  }
  EXPECT_TRUE(std::isfinite(s.gain_sum_nats));
}

// A cache kept across steps gives the bytes of fresh steps while the map
// grows, and reads again only the tiles the insertions reached.
TEST(Replan, CacheGivesTheFreshStepsAndReusesTiles) {
  // 40 x 12 m: 4 x 1 tiles of 24 x 0.5 m cells (the last one part-filled).
  map::OccupancyMap m(0.1);
  add_surface(m, rough, 0.0, 0.0, 40.0, 12.0, map::SensorModel::sonar());
  add_surface(m, rough, 2.0, 2.0, 8.0, 8.0, map::SensorModel::camera());
  AdaptiveOptions o = small_options(40.0, 12.0);
  o.turn_radius = 1.0;
  ReplanCache cache;
  VehiclePose pose{7.5, 5.0, 0.0};
  for (int k = 0; k < 4; ++k) {
    for (Method method : {Method::proposed, Method::fb}) {
      ReplanCache* c = method == Method::proposed ? &cache : nullptr;
      const ReplanStep fresh = replan(m, pose, method, o);
      const ReplanStep kept = c ? replan(m, pose, method, o, *c) : fresh;
      EXPECT_EQ(path_bytes(kept.path), path_bytes(fresh.path)) << "step " << k;
      std::ostringstream a, b;
      write_explain(a, fresh, pose);
      write_explain(b, kept, pose);
      EXPECT_EQ(a.str(), b.str()) << "step " << k;
    }
    // The camera sees another 2 m of the strip, near the first tile only.
    add_surface(m, rough, 8.0 + 2.0 * k, 2.0, 10.0 + 2.0 * k, 8.0, map::SensorModel::camera());
    pose.x += 2.0;
  }
  const ReplanCache::Stats& st = cache.stats();
  EXPECT_EQ(st.tiles_computed + st.tiles_reused, 4u * 4u);  // 4 tiles, 4 steps
  EXPECT_GE(st.tiles_reused, 3u * 2u);     // the tiles east of x = 24 m were kept
  EXPECT_GE(st.tiles_computed, 4u + 3u);   // all at first, then at least one a step
  EXPECT_EQ(st.gain_maps, 4u);             // once a map version
}

// The smoothed path turns no tighter than the radius and never circles: a
// step's headings turn through less than a full turn, from every start
// heading, goals behind the vehicle included.
namespace {

// A 30 x 12 m sonar-seen site whose camera has seen x in [2, 14), y in
// [2, 8), and options with a turning radius of 1.5 m.
map::OccupancyMap turning_site() {
  map::OccupancyMap m(0.1);
  add_surface(m, rough, 0.0, 0.0, 30.0, 12.0, map::SensorModel::sonar());
  add_surface(m, rough, 2.0, 2.0, 14.0, 8.0, map::SensorModel::camera());
  return m;
}
AdaptiveOptions turning_options() {
  AdaptiveOptions o = small_options(30.0, 12.0);
  o.turn_radius = 1.5;
  o.step = 0.25;
  return o;
}
// The headings the path turns through, each step no tighter than the radius.
double turned_within_radius(const Path& path, double radius) {
  double turned = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    const double dyaw = std::abs(std::remainder(path[i].yaw - path[i - 1].yaw, 2.0 * M_PI));
    EXPECT_LE(dyaw, (path[i].s - path[i - 1].s) / radius + 1e-6) << "waypoint " << i;
    turned += dyaw;
  }
  return turned;
}

}  // namespace

TEST(Replan, PathTurnsNoTighterThanTheRadiusAndMakesNoLoop) {
  const map::OccupancyMap m = turning_site();
  const AdaptiveOptions o = turning_options();
  for (Method method : {Method::proposed, Method::fb})
    for (int k = 0; k < 8; ++k) {
      const ReplanStep s = replan(m, {8.0, 5.0, k * M_PI / 4}, method, o);
      ASSERT_GE(s.path.size(), 3u);
      EXPECT_LT(turned_within_radius(s.path, o.turn_radius), 2.0 * M_PI) << "heading " << k;
      EXPECT_EQ(s.sharp_turns, 0u) << "heading " << k;
    }
}

namespace {

// The track of a vehicle that flew 5 m straight, then turned right by
// `turn` radians at radius r, placed so that it ends at (x, y) heading yaw.
Path track_into(double x, double y, double yaw, double r, double turn) {
  Path t{Waypoint{}};
  for (int k = 1; k <= 20; ++k) {
    Waypoint w;
    w.position.x() = 0.25 * k;
    w.s = 0.25 * k;
    t.push_back(w);
  }
  const auto n = static_cast<int>(std::ceil(turn * r / 0.25));
  for (int k = 1; k <= n; ++k) {
    const double a = turn * k / n;
    Waypoint w;
    w.position.x() = 5.0 + r * std::sin(a);
    w.position.y() = -r + r * std::cos(a);
    w.yaw = -a;
    w.s = 5.0 + r * a;
    t.push_back(w);
  }
  const Eigen::Vector2d end = t.back().position.head<2>();
  const double spin = yaw - t.back().yaw;
  const Eigen::Rotation2Dd rot(spin);
  for (Waypoint& w : t) {
    w.position.head<2>() = rot * (w.position.head<2>() - end) + Eigen::Vector2d(x, y);
    w.yaw = std::remainder(w.yaw + spin, 2.0 * M_PI);
  }
  return t;
}

}  // namespace

// Flown after a turn of 200 degrees, the first-ranked goal's shortest
// approach sometimes turns on round over the track; with avoid_loops the
// step then flies another approach that closes no loop, and where the
// shortest one closes none it is flown unchanged.
TEST(Replan, AvoidsTheLoopsTheRecentTrackWouldClose) {
  const map::OccupancyMap m = turning_site();
  const AdaptiveOptions o = turning_options();
  std::size_t looped = 0, mended = 0;
  for (Method method : {Method::proposed, Method::fb})
    for (const Eigen::Vector2d& at : {Eigen::Vector2d(8.0, 5.0), Eigen::Vector2d(5.0, 4.0), Eigen::Vector2d(11.0, 6.5)})
      for (int k = 0; k < 8; ++k) {
        const double yaw = k * M_PI / 4;
        const VehiclePose pose{at.x(), at.y(), yaw, track_into(at.x(), at.y(), yaw, o.turn_radius, 200.0 * M_PI / 180.0)};
        AdaptiveOptions paper = o;
        paper.avoid_loops = false;
        const ReplanStep allow = replan(m, pose, method, paper);
        const ReplanStep avoid = replan(m, pose, method, o);
        EXPECT_EQ(allow.approaches_tried, 1u);
        // The planner checks the whole uncut path; what is flown of it must
        // close no loop wherever the first approach was kept.
        if (avoid.approaches_tried == 1) {
          EXPECT_EQ(path_bytes(avoid.path), path_bytes(allow.path)) << at.transpose() << " heading " << k;
          EXPECT_FALSE(closes_loop(pose.track, avoid.path, o.turn_radius)) << at.transpose() << " heading " << k;
          continue;
        }
        ++looped;
        if (avoid.loop_kept) {
          EXPECT_EQ(path_bytes(avoid.path), path_bytes(allow.path));
          continue;
        }
        ++mended;
        EXPECT_FALSE(closes_loop(pose.track, avoid.path, o.turn_radius)) << at.transpose() << " heading " << k;
        turned_within_radius(avoid.path, o.turn_radius);
      }
  EXPECT_GT(looped, 0u);   // the case arises
  EXPECT_EQ(mended, looped);  // and this open site always leaves a way out
  // Some of these are the loops the flown part alone shows.
  std::size_t flown_loops = 0;
  for (int k = 0; k < 8; ++k) {
    const VehiclePose pose{8.0, 5.0, k * M_PI / 4, track_into(8.0, 5.0, k * M_PI / 4, o.turn_radius, 200.0 * M_PI / 180.0)};
    AdaptiveOptions paper = o;
    paper.avoid_loops = false;
    flown_loops += closes_loop(pose.track, replan(m, pose, Method::proposed, paper).path, o.turn_radius);
  }
  EXPECT_GT(flown_loops, 0u);
}
