// The virtual scene: analytic primitives (plane, sphere, box, cylinder) and triangle meshes,
// each posed in the camera frame (mm) and carrying an albedo (uniform, texture image,
// procedural checkerboard or circle grid). Ray queries are exact in double precision.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/sim/rig.h"

namespace sl::sim {

// Rigid pose: X_camera = R * X_local + t.
struct Pose {
    cv::Matx33d R = cv::Matx33d::eye();
    cv::Vec3d t = {0, 0, 0};

    // R from a Rodrigues (axis * angle) vector in radians.
    static Pose fromRodrigues(const cv::Vec3d& rvec, const cv::Vec3d& t);
};

// Reflectance as a function of the local surface coordinates (u, v) in mm. For planes,
// boxes and meshes (u, v) = local (x, y); for spheres and cylinders an unrolled
// (arc length) parameterisation, see scene.cpp.
struct Albedo {
    enum class Type { Uniform, Texture, Checkerboard, CircleGrid };
    Type type = Type::Uniform;
    double value = 0.7;       // uniform value; for procedural albedos the background
    double foreground = 0.1;  // checkerboard: the dark squares; circle grid: the circles
    // Checkerboard: `rows` x `cols` inner corners, the first at local (0,0), squares of
    // `spacing` mm; the board (squares) spans [-spacing, cols*spacing] x [-spacing,
    // rows*spacing]; outside it `value` (a border).
    // Circle grid: `rows` x `cols` circles of `diameter` mm, centres at (j*spacing, i*spacing).
    int rows = 0, cols = 0;
    double spacing = 10.0;
    double diameter = 5.0;
    // Texture: grey image (CV_32F in [0,1]); texel (i,j) covers local
    // [j*texelMm, (j+1)*texelMm) x [i*texelMm, ...); outside it `value`.
    cv::Mat texture;
    double texelMm = 1.0;

    static Albedo uniform(double a);
    static Albedo checkerboard(int rows, int cols, double squareMm, double dark = 0.05,
                               double light = 0.9);
    static Albedo circleGrid(int rows, int cols, double spacingMm, double diameterMm,
                             double circle = 0.9, double background = 0.05);

    double at(double u, double v) const;
    bool isUniform() const { return type == Type::Uniform; }
};

// Triangle mesh in local coordinates with a bounding-volume hierarchy for ray queries.
class Mesh {
  public:
    Mesh(std::vector<cv::Vec3d> vertices, std::vector<cv::Vec3i> triangles);
    // PLY (through PCL), STL (binary or ASCII) or OBJ (v/f lines). Throws SimError.
    static std::shared_ptr<const Mesh> load(const std::string& path);

    const std::vector<cv::Vec3d>& vertices() const { return vertices_; }
    const std::vector<cv::Vec3i>& triangles() const { return triangles_; }

    // Nearest hit with t in (tmin, tmax): returns true and fills t, the interpolated
    // (smooth) normal and the face index.
    bool intersect(const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax, double& t,
                   cv::Vec3d& normal) const;
    bool occluded(const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax) const;

  private:
    struct Node {
        cv::Vec3d lo, hi;
        int left = -1, right = -1;  // children (inner nodes)
        int first = 0, count = 0;   // triangle range in order_ (leaves, count > 0)
    };
    int build(int first, int count, int depth);
    template <bool AnyHit>
    bool traverse(const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax, double& t,
                  int& face, double& bu, double& bv) const;

    std::vector<cv::Vec3d> vertices_;
    std::vector<cv::Vec3i> triangles_;
    std::vector<cv::Vec3d> vertexNormals_;
    std::vector<int> order_;
    std::vector<Node> nodes_;
};

struct Surface {
    enum class Type { Plane, Sphere, Box, Cylinder, Mesh };
    Type type = Type::Plane;
    std::string name;
    Pose pose;
    // Plane: local z = 0, normal +z; halfSize.x/y bound it (<= 0: unbounded).
    // Sphere: radius. Box: halfSize (x, y, z). Cylinder: axis local z, radius, half height
    // halfSize.z, capped. Mesh: vertices scaled by `scale`.
    cv::Vec3d halfSize = {0, 0, 0};
    double radius = 0;
    double scale = 1.0;
    std::shared_ptr<const Mesh> mesh;
    Albedo albedo;
    // Added to the local surface coordinates before the albedo lookup (lets a bounded plane
    // be centred on its pose while the pattern's origin sits elsewhere).
    cv::Vec2d uvOffset = {0, 0};

    static Surface plane(const Pose& pose, double halfWidth = 0, double halfHeight = 0,
                         Albedo albedo = Albedo::uniform(0.7));
    static Surface sphere(const cv::Vec3d& centre, double radius,
                          Albedo albedo = Albedo::uniform(0.7));
    static Surface box(const Pose& pose, const cv::Vec3d& halfSize,
                       Albedo albedo = Albedo::uniform(0.7));
    static Surface cylinder(const Pose& pose, double radius, double halfHeight,
                            Albedo albedo = Albedo::uniform(0.7));
    static Surface fromMesh(std::shared_ptr<const Mesh> mesh, const Pose& pose, double scale = 1,
                            Albedo albedo = Albedo::uniform(0.7));
};

// Result of a ray query, in the camera frame.
struct Hit {
    double t = 0;         // ray parameter (mm when d is unit length)
    cv::Vec3d point;      // hit point
    cv::Vec3d normal;     // unit normal (not yet oriented toward the viewer)
    double u = 0, v = 0;  // local surface coordinates for the albedo
    int surface = -1;     // index into Scene::surfaces
};

class Scene {
  public:
    std::vector<Surface> surfaces;

    // Reads a scene .yml (cv::FileStorage YAML, see docs/virtual-scanner.md); mesh files are
    // relative to it. Throws SimError naming the file and the problem.
    static Scene load(const std::string& path);
    static Scene loadDefault();  // defaultSceneFile()

    // Nearest hit with t in (tmin, tmax).
    bool intersect(const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax,
                   Hit& hit) const;
    // Any hit with t in (tmin, tmax) (shadow rays).
    bool occluded(const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax) const;
    // Intersects only surface `index` (used for albedo supersampling).
    bool intersectSurface(int index, const cv::Vec3d& o, const cv::Vec3d& d, double tmin,
                          double tmax, Hit& hit) const;
};

// A checkerboard calibration target: `rows` x `cols` inner corners, `squareMm` squares, a
// one-square light border, posed so that inner corner (i=0, j=0) is at pose.t, the board's
// local x axis along the columns and y along the rows, normal = local z.
Surface makeCheckerboard(int rows, int cols, double squareMm, const Pose& pose, double dark = 0.05,
                         double light = 0.9);
// A circle grid target (bright circles on a dark board, as the SLStudio default), circle
// (0,0) at pose.t; margin of one pitch around the grid.
Surface makeCircleGrid(int rows, int cols, double spacingMm, double diameterMm, const Pose& pose,
                       double circle = 0.9, double background = 0.05);
// Ground-truth 3D positions (camera frame, mm) of the inner corners / circle centres, row by
// row: index k = i*cols + j is at pose * (j*spacing, i*spacing, 0).
std::vector<cv::Point3d> targetPoints(int rows, int cols, double spacingMm, const Pose& pose);
// The same points in the board frame (z = 0), as calibrateCamera wants them.
std::vector<cv::Point3f> targetObjectPoints(int rows, int cols, double spacingMm);

}  // namespace sl::sim
