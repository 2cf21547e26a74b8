// Information gain on the paper's site (50 x 75 m at 0.1 m, a synthetic
// uneven seafloor inserted as camera scans), side by side in one process:
//  1. per view: stock OctoMap (OcTree::castRay ignoring unknown cells, then
//     a tree search for the probability, ray by ray) against ours
//     (metrics::view_gain on the engine's brick index), same tree, poses and
//     rays, after one untimed view each; min / median / max seconds a view
//     over repeated runs, the ratio of medians, and how many rays and sums
//     differ; then, untimed, the rays and sums that differ over views along
//     and beyond every edge and corner of the site (footprints half off it
//     and wholly off it), high above it (past the range), under its floor and
//     tilted (rays going up and out of the data), and all views together;
//  2. threads: view_gains over the same views on 1 and 2 threads;
//  3. the gain cache: one replanning step's update after 10 m of camera views
//     (0.5 m cells, stride 2), against recomputing the same window afresh,
//     exact and with the footprint approximation;
//  4. the footprint approximation against the exact gain: Spearman's rank
//     correlation over a 2.5 m grid of the whole site, on the uneven and even
//     synthetic terrains, half surveyed by the camera, with and without a
//     sonar prior everywhere.
//
// Per-view figures are thread CPU seconds (CLOCK_THREAD_CPUTIME_ID), so that
// other work on a shared machine does not enter them; the thread and cache
// figures are wall seconds.
//
//   build/bench/bench_infogain [views] [repetitions] [skip-spearman]
#include <auvsurvey/metrics/gain_cache.hpp>
#include <auvsurvey/metrics/infogain.hpp>
#include <auvsurvey/terrain/synthetic.hpp>
#include <octomap/OcTree.h>

#include "synthetic_site.hpp"
#include "timing.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <sstream>
#include <vector>

using namespace auvsurvey;
using bench::Clock;
using bench::cpu_seconds;
using bench::seconds_since;
using bench::Spread;
using bench::spread;

namespace {


void print_row(const char* what, const Spread& s, const char* unit) {
  std::printf("  %-34s min %9.5f  median %9.5f  max %9.5f %s\n", what, s.min, s.median, s.max, unit);
}

// Stock: one castRay and one search a ray. p[i] is NaN where nothing is met.
double stock_view(const octomap::OcTree& tree, const Pose& pose, const std::vector<Eigen::Vector3d>& rays,
                  double max_range, std::vector<double>& p) {
  const Eigen::Matrix3d r = pose.orientation.toRotationMatrix();
  const octomap::point3d o(pose.position.x(), pose.position.y(), pose.position.z());
  double sum = 0.0;
  p.assign(rays.size(), std::nan(""));
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const Eigen::Vector3d d = (r * rays[i]).normalized();
    octomap::point3d end;
    if (tree.castRay(o, octomap::point3d(d.x(), d.y(), d.z()), end, true, max_range)) {
      p[i] = tree.search(end)->getOccupancy();
      sum += metrics::binary_entropy(p[i]);
    } else {
      sum += std::log(2.0);
    }
  }
  return sum;
}

// Camera scans from 3 m over each 5 m tile west of x_max; with a prior, a
// sonar's coarse soundings (0.5 m) of the whole site from 10 m first.
map::OccupancyMap half_surveyed(const terrain::SyntheticSurface& surface, bool prior) {
  map::OccupancyMap m(0.1);
  if (prior)
    for (double ty = 0.0; ty < 75.0; ty += 5.0)
      for (double tx = 0.0; tx < 50.0; tx += 5.0) {
        std::vector<Eigen::Vector3d> cloud;
        for (double y = ty + 0.25; y < ty + 5.0; y += 0.5)
          for (double x = tx + 0.25; x < tx + 5.0; x += 0.5) cloud.emplace_back(x, y, surface.height(x, y));
        m.insert_scan(cloud, Eigen::Vector3d(tx + 2.5, ty + 2.5, surface.height(tx + 2.5, ty + 2.5) + 10.0),
                      map::SensorModel::sonar());
      }
  for (double ty = 0.0; ty < 75.0; ty += 5.0)
    for (double tx = 0.0; tx < 25.0; tx += 5.0) {
      std::vector<Eigen::Vector3d> cloud;
      double top = -1e9;
      for (int j = 0; j < 50; ++j)
        for (int i = 0; i < 50; ++i) {
          const double x = tx + (i + 0.5) * 0.1, y = ty + (j + 0.5) * 0.1;
          cloud.emplace_back(x, y, surface.height(x, y));
          top = std::max(top, cloud.back().z());
        }
      m.insert_scan(cloud, Eigen::Vector3d(tx + 2.5, ty + 2.5, top + 3.0), map::SensorModel::camera());
    }
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  const int n_views = argc > 1 ? std::max(1, std::atoi(argv[1])) : 8;
  const int reps = argc > 2 ? std::max(1, std::atoi(argv[2])) : 3;
  const bool skip_spearman = argc > 3 && std::atoi(argv[3]) != 0;
  const terrain::SyntheticSurface surface = bench::paper_site();
  auto t0 = Clock::now();
  map::OccupancyMap m = bench::site_map(surface, 50.0, 75.0, 0.1);
  std::printf("map: 50 x 75 m at 0.1 m, %zu leaves, built in %.1f s\n", m.leaf_count(), seconds_since(t0));
  const octomap::OcTree& tree = m.octree();

  metrics::InfoGainOptions o;  // the paper's camera at 3 m, stride 2
  const auto rays = metrics::view_rays(o.camera, o.stride);
  std::vector<Pose> poses;
  std::vector<metrics::ViewPoint> views;
  for (int k = 0; k < n_views; ++k) {
    const double x = 5.0 + 40.0 * (k + 0.5) / n_views, y = 7.5 + 60.0 * (k + 0.5) / n_views;
    const Eigen::Vector3d p(x, y, *metrics::local_surface_z(m, x, y, o.surface_radius) + o.altitude);
    poses.push_back(downward_camera_pose(p, 0.3 * k));
    views.push_back({p, 0.3 * k});
  }
  t0 = Clock::now();
  m.first_occupied(poses[0].position, Eigen::Vector3d(0, 0, -1), 1.0);
  std::printf("brick index (once per map version): %.3f s\n", seconds_since(t0));

  // 1. Per view, interleaved so that drift on a shared machine hits both.
  std::printf("\n1. per view, %zu rays (1024 x 768 camera, stride %d), %d views x %d runs, 1 thread\n", rays.size(),
              o.stride, n_views, reps);
  std::vector<double> t_stock, t_ours, ratios;
  {
    // One untimed view each first: the first view of a process pays for its
    // pages and cold caches, which no view after it does.
    std::vector<double> p;
    stock_view(tree, poses[0], rays, o.max_range, p);
    metrics::view_gain(m, poses[0], rays, o.max_range);
  }
  std::size_t rays_differ = 0, rays_total = 0, sums_differ = 0;
  double worst_rel = 0.0;
  for (int r = 0; r < reps; ++r)
    for (std::size_t k = 0; k < poses.size(); ++k) {
      std::vector<double> p_stock, p_ours;
      double c0 = cpu_seconds();
      const double stock = stock_view(tree, poses[k], rays, o.max_range, p_stock);
      t_stock.push_back(cpu_seconds() - c0);
      c0 = cpu_seconds();
      const double ours = metrics::view_gain(m, poses[k], rays, o.max_range).gain_nats;
      t_ours.push_back(cpu_seconds() - c0);
      ratios.push_back(t_stock.back() / t_ours.back());
      const double rel = std::abs(ours - stock) / stock;
      worst_rel = std::max(worst_rel, rel);
      sums_differ += ours != stock;
      if (r == 0) {
        const Eigen::Matrix3d rot = poses[k].orientation.toRotationMatrix();
        std::vector<Eigen::Vector3d> dirs;
        for (const auto& ray : rays) dirs.push_back(rot * ray);
        m.first_occupied_probabilities(poses[k].position, dirs, o.max_range, p_ours);
        for (std::size_t i = 0; i < rays.size(); ++i)
          rays_differ += !(p_ours[i] == p_stock[i] || (std::isnan(p_ours[i]) && std::isnan(p_stock[i])));
        rays_total += rays.size();
      }
    }
  const Spread s_stock = spread(t_stock), s_ours = spread(t_ours), s_ratio = spread(ratios);
  print_row("stock castRay + search", s_stock, "CPU s/view");
  print_row("ours (view_gain)", s_ours, "CPU s/view");
  print_row("ratio stock/ours, per view", s_ratio, "x");
  std::printf("  ratio of medians %.1fx; stock %.2f M rays/s, ours %.2f M rays/s\n", s_stock.median / s_ours.median,
              rays.size() / s_stock.median / 1e6, rays.size() / s_ours.median / 1e6);
  std::printf("  rays whose first occupied voxel differs: %zu of %zu; sums that differ: %zu of %zu (largest relative "
              "difference %.3g)\n",
              rays_differ, rays_total, sums_differ, t_ours.size(), worst_rel);
  {
    // The edges: x, y on, inside and outside each edge (0 and 50 m, 0 and 75
    // m), so every edge and corner; z at the camera altitude over the nearest
    // ground, at 12 m over it (the 10 m range ends the rays first), and
    // 0.5 m under it; every fourth view tilted 40 degrees about a diagonal.
    std::size_t edge_rays = 0, edge_differ = 0, edge_views = 0, edge_sums = 0;
    const double xs[] = {-3.0, -1.0, 0.0, 1.0, 2.5, 25.0, 47.5, 49.0, 50.0, 51.0, 53.0};
    const double ys[] = {-3.0, -1.0, 0.0, 1.5, 37.5, 73.5, 75.0, 76.0, 78.0};
    for (double y : ys)
      for (double x : xs) {
        const bool interior_x = x > 2.0 && x < 48.0, interior_y = y > 2.0 && y < 73.0;
        if (interior_x && interior_y) continue;  // section 1's poses cover the inside
        const double gx = std::clamp(x, 0.5, 49.5), gy = std::clamp(y, 0.5, 74.5);
        const double ground = *metrics::local_surface_z(m, gx, gy, o.surface_radius);
        for (double dz : {o.altitude, 12.0, -0.5}) {
          const Eigen::Vector3d p(x, y, ground + dz);
          Pose pose = downward_camera_pose(p, 0.7 * edge_views);
          if (edge_views % 4 == 3)
            pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 1, 0).normalized())) *
                               pose.orientation;
          std::vector<double> p_stock, p_ours;
          const double stock = stock_view(tree, pose, rays, o.max_range, p_stock);
          const double ours = metrics::view_gain(m, pose, rays, o.max_range).gain_nats;
          edge_sums += ours != stock;
          const Eigen::Matrix3d rot = pose.orientation.toRotationMatrix();
          std::vector<Eigen::Vector3d> dirs;
          for (const auto& ray : rays) dirs.push_back(rot * ray);
          m.first_occupied_probabilities(pose.position, dirs, o.max_range, p_ours);
          for (std::size_t i = 0; i < rays.size(); ++i)
            edge_differ += !(p_ours[i] == p_stock[i] || (std::isnan(p_ours[i]) && std::isnan(p_stock[i])));
          edge_rays += rays.size();
          ++edge_views;
        }
      }
    std::printf("  edges and corners, above, under and tilted: rays that differ: %zu of %zu; sums that differ: %zu of "
                "%zu views\n",
                edge_differ, edge_rays, edge_sums, edge_views);
    std::printf("  all views: rays that differ: %zu of %zu\n", rays_differ + edge_differ, rays_total + edge_rays);
  }
  {
    // The map's cube: occupied voxels on and near its faces at its high
    // corner (a stock tree read back), rays from 2 cm to 2 m
    // inside each corner and face, its outermost voxel layer included, along
    // the axes, the diagonals and a scatter, cut at 0.3, 2.5 and 8 m (past the
    // faces: out of the key range, where stock castRay gives up); then with
    // voxels at its centre and its low corner too, data spanning the cube.
    for (int corners = 1; corners <= 2; ++corners) {
      const double res = 0.1;
      octomap::OcTree corner_tree(res);
      std::mt19937_64 rng(3);
      for (int c = corners == 1 ? 1 : 0; c <= corners; ++c)
        for (int i = 0; i < 4000; ++i) {
          const int base = c == 0 ? 32768 - 20 : c == 1 ? 65535 - 40 : 0;
          auto key = [&] { return static_cast<octomap::key_type>(base + static_cast<int>(rng() % 41)); };
          octomap::OcTreeKey k(key(), key(), key());
          if (i % 4 == 0 && c > 0) k[i % 3] = c == 1 ? 65535 : 0;
          corner_tree.updateNode(k, i % 5 == 0 ? -1.0f : 2.0f, true);
        }
      corner_tree.updateInnerOccupancy();
      std::stringstream bytes;
      corner_tree.write(bytes);
      std::size_t n = 0, differ = 0;
      try {
        const map::OccupancyMap cm = map::read_map_bytes(bytes.str(), "corners.ot");
        const octomap::OcTree& ct = cm.octree();
        const double edge = res * 32768.0;
        std::uniform_real_distribution<double> u(-1.0, 1.0);
        std::vector<Eigen::Vector3d> dirs;
        for (int x = -1; x <= 1; ++x)
          for (int y = -1; y <= 1; ++y)
            for (int z = -1; z <= 1; ++z)
              if (x || y || z) dirs.emplace_back(x, y, z);
        for (int k = 0; k < 40; ++k) dirs.emplace_back(u(rng), u(rng), u(rng));
        for (double out : {0.02, 0.05, 0.07, 0.55, 2.0})
          for (int sx = -1; sx <= 1; sx += 2)
            for (int sy = -1; sy <= 1; sy += 2)
              for (int sz = -1; sz <= 1; sz += 2)
                for (const Eigen::Vector3d& origin :
                     {Eigen::Vector3d(sx * (edge - out), sy * (edge - out), sz * (edge - out)),
                      Eigen::Vector3d(sx * (edge - out), sy * (edge - 1.3), sz * (edge - 2.1))})
                  for (double range : {0.3, 2.5, 8.0}) {
                    std::vector<double> batch;
                    cm.first_occupied_probabilities(origin, dirs, range, batch);
                    for (std::size_t i = 0; i < dirs.size(); ++i) {
                      const Eigen::Vector3d d = dirs[i].normalized();
                      octomap::point3d end;
                      double p = std::nan("");
                      if (ct.castRay(octomap::point3d(origin.x(), origin.y(), origin.z()),
                                     octomap::point3d(d.x(), d.y(), d.z()), end, true, range))
                        p = ct.search(end)->getOccupancy();
                      const auto one = cm.first_occupied(origin, dirs[i], range);
                      const double q = one ? one->probability : std::nan("");
                      auto same = [&](double a) { return a == p || (std::isnan(a) && std::isnan(p)); };
                      differ += !same(q) || !same(batch[i]);
                      ++n;
                    }
                  }
        std::printf("  the cube's faces, data at %s: rays that differ: %zu of %zu\n",
                    corners == 1 ? "one corner" : "its centre and opposite corners", differ, n);
      } catch (const std::exception& e) {
        std::printf("  the cube's faces, data at %s: failed: %s\n",
                    corners == 1 ? "one corner" : "its centre and opposite corners", e.what());
      }
    }
  }

  // 2. Threads.
  std::printf("\n2. view_gains over the %d views, 1 and 2 threads, %d runs\n", n_views, reps);
  std::vector<double> t1, t2;
  std::vector<metrics::ViewGain> g1, g2;
  for (int r = 0; r < reps; ++r) {
    o.threads = 1;
    t0 = Clock::now();
    g1 = metrics::view_gains(m, views, o);
    t1.push_back(seconds_since(t0));
    o.threads = 2;
    t0 = Clock::now();
    g2 = metrics::view_gains(m, views, o);
    t2.push_back(seconds_since(t0));
  }
  bool same = true;
  for (std::size_t k = 0; k < views.size(); ++k) same = same && g1[k].gain_nats == g2[k].gain_nats;
  const Spread s1 = spread(t1), s2 = spread(t2);
  print_row("1 thread", s1, "s");
  print_row("2 threads", s2, "s");
  std::printf("  speed-up of medians %.2fx; same sums on both: %s\n", s1.median / s2.median, same ? "yes" : "NO");

  // 3. The gain cache around a 10 m camera track, one update period.
  std::printf("\n3. gain cache: 0.5 m cells, stride 2, window 22 x 12 m around a 10 m track at y = 30 m\n");
  o.threads = 2;
  const metrics::Lattice lattice = metrics::lattice_over(Area{{14.0, 24.0}, {36.0, 36.0}}, 0.5);
  metrics::GainCache cache(lattice, o);
  t0 = Clock::now();
  cache.grid(m);
  const double initial = seconds_since(t0);
  std::printf("  initial window: %zu views in %.1f s (2 threads)\n", lattice.size(), initial);
  // 10 m of camera views: a downward stereo cloud every 0.5 m at 3 m altitude.
  t0 = Clock::now();
  for (int f = 0; f <= 20; ++f) {
    const double x = 20.0 + 0.5 * f, y = 30.0;
    std::vector<Eigen::Vector3d> cloud;
    for (int r = 0; r < 96; ++r)
      for (int c = 0; c < 128; ++c) {
        const double px = x - 1.73 + 3.46 * (c + 0.5) / 128, py = y - 1.3 + 2.6 * (r + 0.5) / 96;
        cloud.emplace_back(px, py, surface.height(px, py) + 0.02 * std::sin(37.0 * px + 11.0 * py));
      }
    m.insert_scan(cloud, Eigen::Vector3d(x, y, surface.height(x, y) + 3.0), map::SensorModel::camera());
  }
  std::printf("  inserting 21 views along 10 m: %.2f s\n", seconds_since(t0));
  const std::size_t before = cache.stats().computed;
  t0 = Clock::now();
  const metrics::Grid updated = cache.grid(m);
  const double update = seconds_since(t0);
  std::printf("  update: %zu of %zu cells recomputed (%zu bricks changed) in %.2f s; target 0.2 s\n",
              cache.stats().computed - before, lattice.size(), cache.stats().changed_bricks, update);
  metrics::GainCache fresh(lattice, o);
  t0 = Clock::now();
  const metrics::Grid full = fresh.grid(m);
  const double afresh = seconds_since(t0);
  std::size_t differ = 0;
  for (std::size_t k = 0; k < lattice.size(); ++k)
    differ += updated.layers[0].values[k] != full.layers[0].values[k];
  std::printf("  recomputing the window afresh: %.1f s (%.1fx the update); cells that differ: %zu\n", afresh,
              afresh / update, differ);
  {
    auto fo = o;
    fo.method = metrics::GainMethod::footprint;
    metrics::GainCache fast(lattice, fo);
    fast.grid(m);
    t0 = Clock::now();
    const metrics::Grid g = fast.grid(m);
    std::printf("  footprint approximation, whole window: %.4f s; the whole 50 x 75 m site at 0.5 m (15000 cells):",
                seconds_since(t0));
    metrics::GainCache site(metrics::lattice_over(Area{{0.0, 0.0}, {50.0, 75.0}}, 0.5), fo);
    t0 = Clock::now();
    site.grid(m);
    std::printf(" %.4f s\n", seconds_since(t0));
    (void)g;
  }
  if (skip_spearman) return 0;

  std::printf("\n4. footprint approximation against the exact gain, 2.5 m grid over the site, stride 2, half surveyed\n");
  std::printf("  %-8s %-6s %10s %12s %12s\n", "terrain", "prior", "spearman", "exact s", "footprint s");
  for (terrain::SeafloorKind kind : {terrain::SeafloorKind::uneven, terrain::SeafloorKind::even})
    for (bool prior : {false, true}) {
      const terrain::SyntheticSurface ts = bench::paper_site(kind);
      const map::OccupancyMap hm = half_surveyed(ts, prior);
      const Area site{{0.0, 0.0}, {50.0, 75.0}};
      auto eo = o;
      eo.threads = 2;
      t0 = Clock::now();
      const metrics::Grid exact = metrics::infogain_grid(hm, site, 2.5, eo);
      const double te = seconds_since(t0);
      eo.method = metrics::GainMethod::footprint;
      t0 = Clock::now();
      const metrics::Grid fast = metrics::infogain_grid(hm, site, 2.5, eo);
      const double tf = seconds_since(t0);
      std::printf("  %-8s %-6s %10.4f %12.1f %12.4f\n", terrain::to_string(kind).c_str(), prior ? "sonar" : "none",
                  metrics::spearman(exact.layer("gain_nats").values, fast.layer("gain_nats").values), te, tf);
    }
  return 0;
}
