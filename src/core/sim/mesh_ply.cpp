// PLY meshes through PCL (kept apart: the PCL headers are expensive to compile).
#include <pcl/PolygonMesh.h>
#include <pcl/conversions.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <string>
#include <vector>

#include "core/sim/scene.h"

namespace sl::sim {

void loadPlyMesh(const std::string& path, std::vector<cv::Vec3d>& vertices,
                 std::vector<cv::Vec3i>& triangles) {
    pcl::PolygonMesh mesh;
    pcl::PLYReader reader;
    if (reader.read(path, mesh) < 0)
        throw SimError("mesh file " + path + ": not a readable PLY mesh");
    pcl::PointCloud<pcl::PointXYZ> cloud;
    pcl::fromPCLPointCloud2(mesh.cloud, cloud);
    vertices.reserve(cloud.size());
    for (const auto& p : cloud.points) vertices.emplace_back(p.x, p.y, p.z);
    for (const auto& poly : mesh.polygons) {
        const auto& v = poly.vertices;
        if (v.size() < 3) continue;
        for (size_t k = 1; k + 1 < v.size(); ++k)
            triangles.emplace_back(static_cast<int>(v[0]), static_cast<int>(v[k]),
                                   static_cast<int>(v[k + 1]));
    }
}

}  // namespace sl::sim
