// The oct-insert program end to end against stock OctoMap: the same PCD files
// loaded by PCL and inserted with octomap::OcTree::insertPointCloud from their
// VIEWPOINT must give a map whose every leaf has the same log-odds as the map
// oct-insert writes (read back with OctoMap's own reader).
#include <gtest/gtest.h>
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>

namespace fs = std::filesystem;

TEST(OctInsertTool, LeavesEqualStockInsertPointCloud) {
  const std::string data = AUVSURVEY_TEST_DATA;
  const std::string tool = std::string(AUVSURVEY_TOOL_DIR) + "/oct-insert";
  if (!fs::exists(tool)) GTEST_SKIP() << "oct-insert not built";
  const fs::path out = fs::temp_directory_path() / ("oct-insert-conformance-" + std::to_string(::getpid()) + ".ot");
  const std::vector<std::string> clouds = {data + "/patch-a.pcd", data + "/patch-b.pcd", data + "/patch-c.pcd"};
  for (double res : {0.1, 0.05}) {
    std::string cmd = tool + " -q -r " + std::to_string(res) + " -o " + out.string();
    for (const auto& c : clouds) cmd += " " + c;
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;

    octomap::OcTree stock(res);
    for (const auto& c : clouds) {
      pcl::PointCloud<pcl::PointXYZ> cloud;
      ASSERT_EQ(pcl::io::loadPCDFile(c, cloud), 0);
      octomap::Pointcloud points;
      for (const auto& p : cloud) points.push_back(p.x, p.y, p.z);
      const auto& o = cloud.sensor_origin_;
      stock.insertPointCloud(points, octomap::point3d(o.x(), o.y(), o.z()), 10.0);
    }
    std::unique_ptr<octomap::AbstractOcTree> read(octomap::AbstractOcTree::read(out.string()));
    auto* ours = dynamic_cast<octomap::OcTree*>(read.get());
    ASSERT_NE(ours, nullptr);
    ASSERT_EQ(ours->size(), stock.size());
    std::size_t leaves = 0;
    for (auto it = stock.begin_leafs(); it != stock.end_leafs(); ++it, ++leaves) {
      const octomap::OcTreeNode* node = ours->search(it.getKey(), it.getDepth());
      ASSERT_NE(node, nullptr);
      ASSERT_EQ(node->getLogOdds(), it->getLogOdds());
    }
    EXPECT_GT(leaves, 500u);
  }
  fs::remove(out);
}
