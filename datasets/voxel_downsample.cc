// The only file that includes PCL: its headers are heavy and its voxel grid is all we use.
#include "datasets/observation_renderer.h"

#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <map>

namespace gf {

void VoxelDownsample(double voxel_size,
                     std::vector<Eigen::Vector3f>* points,
                     std::vector<int32_t>* labels) {
  if (points->empty()) return;
  auto input = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  input->reserve(points->size());
  for (const Eigen::Vector3f& p : *points) input->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(input);
  const float leaf = static_cast<float>(voxel_size);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.setMinimumPointsNumberPerVoxel(1);
  // The leaf layout maps every input point to its output centroid, which the labels need.
  grid.setSaveLeafLayout(true);
  pcl::PointCloud<pcl::PointXYZ> output;
  grid.filter(output);

  // Majority label per voxel; std::map iterates labels in ascending order, so ties go low.
  std::vector<std::map<int32_t, int>> votes(output.size());
  for (size_t i = 0; i < input->size(); ++i) {
    const int voxel = grid.getCentroidIndex((*input)[i]);
    if (voxel >= 0 && static_cast<size_t>(voxel) < votes.size()) ++votes[voxel][(*labels)[i]];
  }
  points->clear();
  labels->clear();
  for (size_t k = 0; k < output.size(); ++k) {
    points->emplace_back(output[k].x, output[k].y, output[k].z);
    int32_t best = -1;
    int best_count = 0;
    for (const auto& [label, count] : votes[k]) {
      if (count > best_count) best = label, best_count = count;
    }
    labels->push_back(best);
  }
}

}  // namespace gf
