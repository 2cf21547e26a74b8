#include <auvsurvey/map/occupancy_map.hpp>
#include <auvsurvey/version.hpp>

#include <iostream>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  auvsurvey::map::OccupancyMap map(0.1);
  map.insert_scan({Eigen::Vector3d(0, 0, 0)}, Eigen::Vector3d(0, 0, 2), auvsurvey::map::SensorModel::camera());
  map.write(argv[1]);
  std::cout << auvsurvey::kVersion << ' ' << auvsurvey::map::OccupancyMap::read(argv[1]).leaf_count() << '\n';
  return 0;
}
