#include "core/sim/scene.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

namespace fs = std::filesystem;

namespace sl::sim {

Pose Pose::fromRodrigues(const cv::Vec3d& rvec, const cv::Vec3d& t) {
    Pose p;
    cv::Rodrigues(rvec, p.R);
    p.t = t;
    return p;
}

// ---- albedo ------------------------------------------------------------------------------

Albedo Albedo::uniform(double a) {
    Albedo al;
    al.value = a;
    return al;
}

Albedo Albedo::checkerboard(int rows, int cols, double squareMm, double dark, double light) {
    Albedo al;
    al.type = Type::Checkerboard;
    al.rows = rows;
    al.cols = cols;
    al.spacing = squareMm;
    al.foreground = dark;
    al.value = light;
    return al;
}

Albedo Albedo::circleGrid(int rows, int cols, double spacingMm, double diameterMm, double circle,
                          double background) {
    Albedo al;
    al.type = Type::CircleGrid;
    al.rows = rows;
    al.cols = cols;
    al.spacing = spacingMm;
    al.diameter = diameterMm;
    al.foreground = circle;
    al.value = background;
    return al;
}

double Albedo::at(double u, double v) const {
    switch (type) {
        case Type::Uniform:
            return value;
        case Type::Checkerboard: {
            const double cx = std::floor(u / spacing), cy = std::floor(v / spacing);
            if (cx < -1 || cy < -1 || cx > cols - 1 || cy > rows - 1) return value;
            const long parity = (static_cast<long>(cx) + static_cast<long>(cy)) & 1L;
            return parity == 0 ? foreground : value;
        }
        case Type::CircleGrid: {
            const double j = std::round(u / spacing), i = std::round(v / spacing);
            if (j < 0 || i < 0 || j > cols - 1 || i > rows - 1) return value;
            const double du = u - j * spacing, dv = v - i * spacing;
            return du * du + dv * dv < 0.25 * diameter * diameter ? foreground : value;
        }
        case Type::Texture: {
            if (texture.empty()) return value;
            const double x = u / texelMm - 0.5, y = v / texelMm - 0.5;
            if (x < -0.5 || y < -0.5 || x > texture.cols - 0.5 || y > texture.rows - 0.5)
                return value;
            const int x0 = std::clamp(static_cast<int>(std::floor(x)), 0, texture.cols - 1);
            const int y0 = std::clamp(static_cast<int>(std::floor(y)), 0, texture.rows - 1);
            const int x1 = std::min(x0 + 1, texture.cols - 1),
                      y1 = std::min(y0 + 1, texture.rows - 1);
            const double fx = std::clamp(x - x0, 0.0, 1.0), fy = std::clamp(y - y0, 0.0, 1.0);
            const float* r0 = texture.ptr<float>(y0);
            const float* r1 = texture.ptr<float>(y1);
            return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x1]) +
                   fy * ((1 - fx) * r1[x0] + fx * r1[x1]);
        }
    }
    return value;
}

// ---- surfaces ----------------------------------------------------------------------------

Surface Surface::plane(const Pose& pose, double hw, double hh, Albedo albedo) {
    Surface s;
    s.type = Type::Plane;
    s.pose = pose;
    s.halfSize = {hw, hh, 0};
    s.albedo = std::move(albedo);
    return s;
}

Surface Surface::sphere(const cv::Vec3d& centre, double radius, Albedo albedo) {
    Surface s;
    s.type = Type::Sphere;
    s.pose.t = centre;
    s.radius = radius;
    s.albedo = std::move(albedo);
    return s;
}

Surface Surface::box(const Pose& pose, const cv::Vec3d& halfSize, Albedo albedo) {
    Surface s;
    s.type = Type::Box;
    s.pose = pose;
    s.halfSize = halfSize;
    s.albedo = std::move(albedo);
    return s;
}

Surface Surface::cylinder(const Pose& pose, double radius, double halfHeight, Albedo albedo) {
    Surface s;
    s.type = Type::Cylinder;
    s.pose = pose;
    s.radius = radius;
    s.halfSize = {radius, radius, halfHeight};
    s.albedo = std::move(albedo);
    return s;
}

Surface Surface::fromMesh(std::shared_ptr<const Mesh> mesh, const Pose& pose, double scale,
                          Albedo albedo) {
    Surface s;
    s.type = Type::Mesh;
    s.pose = pose;
    s.mesh = std::move(mesh);
    s.scale = scale;
    s.albedo = std::move(albedo);
    return s;
}

namespace {
// A bounded plane centred on the target, whose albedo origin is the first corner / circle.
Surface boardPlane(int rows, int cols, double s, double marginSquares, const Pose& pose,
                   Albedo albedo, const char* name) {
    const cv::Vec3d centreLocal(0.5 * (cols - 1) * s, 0.5 * (rows - 1) * s, 0);
    Pose centred = pose;
    centred.t = pose.t + pose.R * centreLocal;
    Surface b = Surface::plane(centred, 0.5 * (cols - 1) * s + marginSquares * s,
                               0.5 * (rows - 1) * s + marginSquares * s, std::move(albedo));
    b.uvOffset = {centreLocal[0], centreLocal[1]};
    b.name = name;
    return b;
}
}  // namespace

Surface makeCheckerboard(int rows, int cols, double squareMm, const Pose& pose, double dark,
                         double light) {
    // Squares span one square beyond the outer corners, then one square of light border.
    return boardPlane(rows, cols, squareMm, 2.0, pose,
                      Albedo::checkerboard(rows, cols, squareMm, dark, light), "checkerboard");
}

Surface makeCircleGrid(int rows, int cols, double spacingMm, double diameterMm, const Pose& pose,
                       double circle, double background) {
    return boardPlane(rows, cols, spacingMm, 1.0, pose,
                      Albedo::circleGrid(rows, cols, spacingMm, diameterMm, circle, background),
                      "circlegrid");
}

std::vector<cv::Point3d> targetPoints(int rows, int cols, double spacingMm, const Pose& pose) {
    std::vector<cv::Point3d> pts;
    pts.reserve(static_cast<size_t>(rows) * cols);
    for (int i = 0; i < rows; ++i)
        for (int j = 0; j < cols; ++j) {
            const cv::Vec3d X = pose.R * cv::Vec3d(j * spacingMm, i * spacingMm, 0) + pose.t;
            pts.emplace_back(X[0], X[1], X[2]);
        }
    return pts;
}

std::vector<cv::Point3f> targetObjectPoints(int rows, int cols, double spacingMm) {
    std::vector<cv::Point3f> pts;
    for (int i = 0; i < rows; ++i)
        for (int j = 0; j < cols; ++j)
            pts.emplace_back(static_cast<float>(j * spacingMm), static_cast<float>(i * spacingMm),
                             0.f);
    return pts;
}

// ---- ray queries -------------------------------------------------------------------------

namespace {

struct LocalHit {
    double t;
    cv::Vec3d n;  // local normal
    double u, v;
};

bool hitPlane(const Surface& s, const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax,
              LocalHit& h) {
    if (d[2] == 0) return false;
    const double t = -o[2] / d[2];
    if (!(t > tmin && t < tmax)) return false;
    const double x = o[0] + t * d[0], y = o[1] + t * d[1];
    if (s.halfSize[0] > 0 && std::abs(x) > s.halfSize[0]) return false;
    if (s.halfSize[1] > 0 && std::abs(y) > s.halfSize[1]) return false;
    h = {t, {0, 0, 1}, x, y};
    return true;
}

bool hitSphere(const Surface& s, const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax,
               LocalHit& h) {
    // |o + t d|^2 = r^2 with the numerically stable quadratic.
    const double a = d.dot(d), b = o.dot(d), c = o.dot(o) - s.radius * s.radius;
    const double disc = b * b - a * c;
    if (disc < 0) return false;
    const double sq = std::sqrt(disc);
    const double q = b > 0 ? -(b + sq) : -(b - sq);
    double t0 = q / a, t1 = (q != 0) ? c / q : t0;
    if (t0 > t1) std::swap(t0, t1);
    double t = t0;
    if (!(t > tmin && t < tmax)) {
        t = t1;
        if (!(t > tmin && t < tmax)) return false;
    }
    const cv::Vec3d p = o + t * d;
    const cv::Vec3d n = p / s.radius;
    h = {t, n, s.radius * std::atan2(p[0], -p[2]),
         s.radius * std::asin(std::clamp(n[1], -1.0, 1.0))};
    return true;
}

bool hitBox(const Surface& s, const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax,
            LocalHit& h) {
    double tn = -1e300, tf = 1e300;
    int an = -1, af = -1;
    for (int i = 0; i < 3; ++i) {
        const double hs = s.halfSize[i];
        if (d[i] == 0) {
            if (std::abs(o[i]) > hs) return false;
            continue;
        }
        double t0 = (-hs - o[i]) / d[i], t1 = (hs - o[i]) / d[i];
        if (t0 > t1) std::swap(t0, t1);
        if (t0 > tn) tn = t0, an = i;
        if (t1 < tf) tf = t1, af = i;
    }
    if (tn > tf) return false;
    double t = tn;
    int axis = an;
    if (!(t > tmin && t < tmax)) {
        t = tf;
        axis = af;
        if (!(t > tmin && t < tmax)) return false;
    }
    if (axis < 0) return false;
    const cv::Vec3d p = o + t * d;
    cv::Vec3d n(0, 0, 0);
    n[axis] = p[axis] > 0 ? 1 : -1;
    const int ua = axis == 0 ? 1 : 0, va = axis == 2 ? 1 : 2;
    h = {t, n, p[ua], p[va]};
    return true;
}

bool hitCylinder(const Surface& s, const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax,
                 LocalHit& h) {
    const double r = s.radius, hh = s.halfSize[2];
    bool found = false;
    double best = tmax;
    // Side: x^2 + y^2 = r^2, |z| <= hh.
    const double a = d[0] * d[0] + d[1] * d[1];
    if (a > 0) {
        const double b = o[0] * d[0] + o[1] * d[1];
        const double c = o[0] * o[0] + o[1] * o[1] - r * r;
        const double disc = b * b - a * c;
        if (disc >= 0) {
            const double sq = std::sqrt(disc);
            const double q = b > 0 ? -(b + sq) : -(b - sq);
            const double roots[2] = {q / a, q != 0 ? c / q : q / a};
            for (double t : roots) {
                if (!(t > tmin && t < best)) continue;
                const cv::Vec3d p = o + t * d;
                if (std::abs(p[2]) > hh) continue;
                best = t;
                found = true;
                h = {t, cv::normalize(cv::Vec3d(p[0], p[1], 0)), r * std::atan2(p[1], p[0]), p[2]};
            }
        }
    }
    // Caps z = +-hh.
    if (d[2] != 0) {
        for (double zc : {-hh, hh}) {
            const double t = (zc - o[2]) / d[2];
            if (!(t > tmin && t < best)) continue;
            const cv::Vec3d p = o + t * d;
            if (p[0] * p[0] + p[1] * p[1] > r * r) continue;
            best = t;
            found = true;
            h = {t, {0, 0, zc > 0 ? 1.0 : -1.0}, p[0], p[1]};
        }
    }
    return found;
}

bool hitLocal(const Surface& s, const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax,
              LocalHit& h) {
    switch (s.type) {
        case Surface::Type::Plane:
            return hitPlane(s, o, d, tmin, tmax, h);
        case Surface::Type::Sphere:
            return hitSphere(s, o, d, tmin, tmax, h);
        case Surface::Type::Box:
            return hitBox(s, o, d, tmin, tmax, h);
        case Surface::Type::Cylinder:
            return hitCylinder(s, o, d, tmin, tmax, h);
        case Surface::Type::Mesh: {
            if (!s.mesh) return false;
            // Scaling o and d together keeps the ray parameter t unchanged.
            double t;
            cv::Vec3d n;
            if (!s.mesh->intersect(o / s.scale, d / s.scale, tmin, tmax, t, n)) return false;
            const cv::Vec3d p = o + t * d;
            h = {t, n, p[0], p[1]};
            return true;
        }
    }
    return false;
}

bool hitWorld(const Surface& s, const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax,
              Hit& hit) {
    const cv::Matx33d Rt = s.pose.R.t();
    const cv::Vec3d ol = Rt * (o - s.pose.t), dl = Rt * d;
    LocalHit h;
    if (!hitLocal(s, ol, dl, tmin, tmax, h)) return false;
    hit.t = h.t;
    hit.point = o + h.t * d;
    hit.normal = cv::normalize(s.pose.R * h.n);
    hit.u = h.u + s.uvOffset[0];
    hit.v = h.v + s.uvOffset[1];
    return true;
}

}  // namespace

bool Scene::intersect(const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax,
                      Hit& hit) const {
    bool found = false;
    for (size_t i = 0; i < surfaces.size(); ++i) {
        Hit h;
        if (hitWorld(surfaces[i], o, d, tmin, tmax, h)) {
            tmax = h.t;
            hit = h;
            hit.surface = static_cast<int>(i);
            found = true;
        }
    }
    return found;
}

bool Scene::occluded(const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax) const {
    for (const Surface& s : surfaces) {
        const cv::Matx33d Rt = s.pose.R.t();
        const cv::Vec3d ol = Rt * (o - s.pose.t), dl = Rt * d;
        if (s.type == Surface::Type::Mesh) {
            if (s.mesh && s.mesh->occluded(ol / s.scale, dl / s.scale, tmin, tmax)) return true;
            continue;
        }
        LocalHit h;
        if (hitLocal(s, ol, dl, tmin, tmax, h)) return true;
    }
    return false;
}

bool Scene::intersectSurface(int index, const cv::Vec3d& o, const cv::Vec3d& d, double tmin,
                             double tmax, Hit& hit) const {
    if (index < 0 || index >= static_cast<int>(surfaces.size())) return false;
    if (!hitWorld(surfaces[index], o, d, tmin, tmax, hit)) return false;
    hit.surface = index;
    return true;
}

// ---- scene files -------------------------------------------------------------------------

namespace {

std::vector<double> readVector(const cv::FileNode& n, const std::string& key, size_t minSize,
                               size_t maxSize, const std::string& where) {
    std::vector<double> v;
    const cv::FileNode k = n[key];
    if (k.empty()) return v;
    if (k.isSeq()) {
        for (const auto& e : k) {
            if (!e.isReal() && !e.isInt())
                throw SimError(where + ": '" + key + "' must hold numbers");
            v.push_back(static_cast<double>(e));
        }
    } else if (k.isReal() || k.isInt()) {
        v.push_back(static_cast<double>(k));
    } else {
        throw SimError(where + ": '" + key + "' must be a number or a list of numbers");
    }
    if (v.size() < minSize || v.size() > maxSize)
        throw SimError(where + ": '" + key + "' must have " + std::to_string(minSize) +
                       (minSize == maxSize ? "" : "-" + std::to_string(maxSize)) + " values");
    for (double x : v)
        if (!std::isfinite(x)) throw SimError(where + ": '" + key + "' is not finite");
    return v;
}

double readNumber(const cv::FileNode& n, const std::string& key, double fallback,
                  const std::string& where, bool required = false) {
    const cv::FileNode k = n[key];
    if (k.empty()) {
        if (required) throw SimError(where + ": missing key '" + key + "'");
        return fallback;
    }
    if (!k.isReal() && !k.isInt()) throw SimError(where + ": '" + key + "' must be a number");
    const double v = static_cast<double>(k);
    if (!std::isfinite(v)) throw SimError(where + ": '" + key + "' is not finite");
    return v;
}

std::string readString(const cv::FileNode& n, const std::string& key, const std::string& where,
                       bool required) {
    const cv::FileNode k = n[key];
    if (k.empty()) {
        if (required) throw SimError(where + ": missing key '" + key + "'");
        return {};
    }
    if (!k.isString()) throw SimError(where + ": '" + key + "' must be a string");
    return static_cast<std::string>(k);
}

Albedo readAlbedo(const cv::FileNode& n, const fs::path& base, const std::string& where) {
    const cv::FileNode a = n["albedo"];
    if (a.empty()) return Albedo::uniform(0.7);
    if (a.isReal() || a.isInt()) return Albedo::uniform(static_cast<double>(a));
    if (!a.isMap()) throw SimError(where + ": 'albedo' must be a number or a map");
    const std::string w = where + " albedo";
    const std::string type = readString(a, "type", w, false);
    Albedo al;
    if (type.empty() || type == "uniform") {
        al = Albedo::uniform(readNumber(a, "value", 0.7, w));
    } else if (type == "checkerboard") {
        al = Albedo::checkerboard(static_cast<int>(readNumber(a, "rows", 0, w, true)),
                                  static_cast<int>(readNumber(a, "cols", 0, w, true)),
                                  readNumber(a, "spacing", 10, w, true),
                                  readNumber(a, "dark", 0.05, w), readNumber(a, "light", 0.9, w));
        if (al.rows < 1 || al.cols < 1 || !(al.spacing > 0))
            throw SimError(w + ": rows, cols and spacing must be positive");
    } else if (type == "circles") {
        al = Albedo::circleGrid(
            static_cast<int>(readNumber(a, "rows", 0, w, true)),
            static_cast<int>(readNumber(a, "cols", 0, w, true)),
            readNumber(a, "spacing", 10, w, true), readNumber(a, "diameter", 5, w, true),
            readNumber(a, "circle", 0.9, w), readNumber(a, "background", 0.05, w));
        if (al.rows < 1 || al.cols < 1 || !(al.spacing > 0) || !(al.diameter > 0))
            throw SimError(w + ": rows, cols, spacing and diameter must be positive");
    } else if (type == "texture") {
        fs::path file = readString(a, "file", w, true);
        if (file.is_relative()) file = base / file;
        cv::Mat img = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
        if (img.empty()) throw SimError(w + ": cannot read texture image " + file.string());
        img.convertTo(al.texture, CV_32F, 1.0 / 255.0);
        al.type = Albedo::Type::Texture;
        al.texelMm = readNumber(a, "texel_mm", 1.0, w);
        al.value = readNumber(a, "value", 0.7, w);
        if (!(al.texelMm > 0)) throw SimError(w + ": texel_mm must be positive");
    } else {
        throw SimError(w + ": unknown albedo type '" + type +
                       "' (uniform, checkerboard, circles, texture)");
    }
    for (double x : {al.value, al.foreground})
        if (x < 0 || x > 1) throw SimError(w + ": albedo values must lie in [0, 1]");
    return al;
}

Pose readPose(const cv::FileNode& n, const std::string& where, bool isPlane) {
    const auto pos = readVector(n, "position", 3, 3, where);
    if (pos.empty()) throw SimError(where + ": missing key 'position' ([x, y, z] mm)");
    Pose p;
    p.t = {pos[0], pos[1], pos[2]};
    const auto rot = readVector(n, "rotation_deg", 3, 3, where);
    const auto normal = readVector(n, "normal", 3, 3, where);
    if (!rot.empty() && !normal.empty())
        throw SimError(where + ": give either 'rotation_deg' or 'normal', not both");
    if (!rot.empty()) {
        const double k = CV_PI / 180.0;
        p = Pose::fromRodrigues({rot[0] * k, rot[1] * k, rot[2] * k}, p.t);
    } else if (!normal.empty()) {
        if (!isPlane) throw SimError(where + ": 'normal' is only for planes");
        cv::Vec3d z(normal[0], normal[1], normal[2]);
        if (cv::norm(z) == 0) throw SimError(where + ": 'normal' is zero");
        z = cv::normalize(z);
        // Keep local x as close to camera x as possible.
        cv::Vec3d x = cv::Vec3d(1, 0, 0) - z * z[0];
        if (cv::norm(x) < 1e-6) x = cv::Vec3d(0, 1, 0) - z * z[1];
        x = cv::normalize(x);
        const cv::Vec3d y = z.cross(x);
        p.R = cv::Matx33d(x[0], y[0], z[0], x[1], y[1], z[1], x[2], y[2], z[2]);
    }
    return p;
}

}  // namespace

Scene Scene::load(const std::string& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw SimError("scene file " + path + ": not found");
    cv::FileStorage store;
    try {
        store.open(path, cv::FileStorage::READ);
    } catch (const cv::Exception& e) {
        throw SimError("scene file " + path + ": cannot be parsed (" + e.err + ")");
    }
    if (!store.isOpened()) throw SimError("scene file " + path + ": cannot be parsed as YAML/XML");
    const cv::FileNode list = store["surfaces"];
    if (list.empty() || !list.isSeq() || list.size() == 0)
        throw SimError("scene file " + path + ": missing or empty list 'surfaces'");
    const fs::path base = fs::path(path).parent_path();
    Scene scene;
    int index = 0;
    for (const auto& n : list) {
        const std::string where = "scene file " + path + ": surface " + std::to_string(index++);
        if (!n.isMap()) throw SimError(where + " is not a map");
        const std::string type = readString(n, "type", where, true);
        Surface s;
        s.name = readString(n, "name", where, false);
        s.albedo = readAlbedo(n, base, where);
        if (type == "plane") {
            s.type = Surface::Type::Plane;
            s.pose = readPose(n, where, true);
            const auto size = readVector(n, "size", 2, 2, where);
            if (!size.empty()) {
                if (!(size[0] > 0 && size[1] > 0))
                    throw SimError(where + ": size must be positive");
                s.halfSize = {size[0] / 2, size[1] / 2, 0};
            }
        } else if (type == "sphere") {
            s.type = Surface::Type::Sphere;
            s.pose = readPose(n, where, false);
            s.radius = readNumber(n, "radius", 0, where, true);
            if (!(s.radius > 0)) throw SimError(where + ": radius must be positive");
        } else if (type == "box") {
            s.type = Surface::Type::Box;
            s.pose = readPose(n, where, false);
            const auto size = readVector(n, "size", 3, 3, where);
            if (size.empty()) throw SimError(where + ": missing key 'size' ([x, y, z] mm)");
            if (!(size[0] > 0 && size[1] > 0 && size[2] > 0))
                throw SimError(where + ": size must be positive");
            s.halfSize = {size[0] / 2, size[1] / 2, size[2] / 2};
        } else if (type == "cylinder") {
            s.type = Surface::Type::Cylinder;
            s.pose = readPose(n, where, false);
            s.radius = readNumber(n, "radius", 0, where, true);
            const double h = readNumber(n, "height", 0, where, true);
            if (!(s.radius > 0 && h > 0))
                throw SimError(where + ": radius and height must be positive");
            s.halfSize = {s.radius, s.radius, h / 2};
        } else if (type == "mesh") {
            s.type = Surface::Type::Mesh;
            s.pose = readPose(n, where, false);
            fs::path file = readString(n, "file", where, true);
            if (file.is_relative()) file = base / file;
            try {
                s.mesh = Mesh::load(file.string());
            } catch (const SimError& e) {
                throw SimError(where + ": " + e.what());
            }
            s.scale = readNumber(n, "scale", 1.0, where);
            if (!(s.scale > 0)) throw SimError(where + ": scale must be positive");
        } else {
            throw SimError(where + ": unknown type '" + type +
                           "' (plane, sphere, box, cylinder, mesh)");
        }
        scene.surfaces.push_back(std::move(s));
    }
    return scene;
}

Scene Scene::loadDefault() {
    return load(defaultSceneFile());
}

}  // namespace sl::sim
