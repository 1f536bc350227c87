// Triangle mesh ray queries (median-split BVH) and the STL/OBJ readers. PLY goes through PCL
// in mesh_ply.cpp so that the PCL headers stay in one translation unit.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/sim/scene.h"

namespace fs = std::filesystem;

namespace sl::sim {

// Defined in mesh_ply.cpp.
void loadPlyMesh(const std::string& path, std::vector<cv::Vec3d>& vertices,
                 std::vector<cv::Vec3i>& triangles);

namespace {
constexpr int kLeafSize = 4;

bool rayBox(const cv::Vec3d& o, const cv::Vec3d& inv, const cv::Vec3d& lo, const cv::Vec3d& hi,
            double tmin, double tmax) {
    for (int i = 0; i < 3; ++i) {
        double t0 = (lo[i] - o[i]) * inv[i], t1 = (hi[i] - o[i]) * inv[i];
        if (t0 > t1) std::swap(t0, t1);
        // NaN (0 * inf) when the ray lies in a slab plane: treat as inside.
        if (t0 == t0) tmin = std::max(tmin, t0);
        if (t1 == t1) tmax = std::min(tmax, t1);
        if (tmin > tmax) return false;
    }
    return true;
}

// Moller-Trumbore; returns t and barycentrics.
bool rayTriangle(const cv::Vec3d& o, const cv::Vec3d& d, const cv::Vec3d& a, const cv::Vec3d& b,
                 const cv::Vec3d& c, double& t, double& u, double& v) {
    const cv::Vec3d e1 = b - a, e2 = c - a;
    const cv::Vec3d p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-300) return false;
    const double inv = 1.0 / det;
    const cv::Vec3d s = o - a;
    u = s.dot(p) * inv;
    if (u < 0 || u > 1) return false;
    const cv::Vec3d q = s.cross(e1);
    v = d.dot(q) * inv;
    if (v < 0 || u + v > 1) return false;
    t = e2.dot(q) * inv;
    return true;
}
}  // namespace

Mesh::Mesh(std::vector<cv::Vec3d> vertices, std::vector<cv::Vec3i> triangles)
    : vertices_(std::move(vertices)), triangles_(std::move(triangles)) {
    const int nv = static_cast<int>(vertices_.size());
    for (const auto& t : triangles_)
        for (int k = 0; k < 3; ++k)
            if (t[k] < 0 || t[k] >= nv) throw SimError("mesh: triangle index out of range");
    // Area-weighted vertex normals for smooth shading.
    vertexNormals_.assign(vertices_.size(), cv::Vec3d(0, 0, 0));
    for (const auto& t : triangles_) {
        const cv::Vec3d n =
            (vertices_[t[1]] - vertices_[t[0]]).cross(vertices_[t[2]] - vertices_[t[0]]);
        for (int k = 0; k < 3; ++k) vertexNormals_[t[k]] += n;
    }
    for (auto& n : vertexNormals_) {
        const double l = cv::norm(n);
        if (l > 0) n /= l;
    }
    order_.resize(triangles_.size());
    for (size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
    nodes_.reserve(2 * triangles_.size() / kLeafSize + 2);
    if (!triangles_.empty()) build(0, static_cast<int>(triangles_.size()), 0);
}

int Mesh::build(int first, int count, int depth) {
    Node node;
    node.lo = {1e300, 1e300, 1e300};
    node.hi = {-1e300, -1e300, -1e300};
    cv::Vec3d clo = node.lo, chi = node.hi;
    for (int i = first; i < first + count; ++i) {
        const cv::Vec3i& t = triangles_[order_[i]];
        cv::Vec3d c(0, 0, 0);
        for (int k = 0; k < 3; ++k) {
            const cv::Vec3d& p = vertices_[t[k]];
            c += p / 3.0;
            for (int a = 0; a < 3; ++a) {
                node.lo[a] = std::min(node.lo[a], p[a]);
                node.hi[a] = std::max(node.hi[a], p[a]);
            }
        }
        for (int a = 0; a < 3; ++a) {
            clo[a] = std::min(clo[a], c[a]);
            chi[a] = std::max(chi[a], c[a]);
        }
    }
    const int index = static_cast<int>(nodes_.size());
    nodes_.push_back(node);
    if (count <= kLeafSize || depth > 60) {
        nodes_[index].first = first;
        nodes_[index].count = count;
        return index;
    }
    int axis = 0;
    for (int a = 1; a < 3; ++a)
        if (chi[a] - clo[a] > chi[axis] - clo[axis]) axis = a;
    const int mid = first + count / 2;
    auto centroid = [&](int tri) {
        const cv::Vec3i& t = triangles_[tri];
        return vertices_[t[0]][axis] + vertices_[t[1]][axis] + vertices_[t[2]][axis];
    };
    std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                     [&](int a, int b) { return centroid(a) < centroid(b); });
    const int left = build(first, mid - first, depth + 1);
    const int right = build(mid, first + count - mid, depth + 1);
    nodes_[index].left = left;
    nodes_[index].right = right;
    return index;
}

template <bool AnyHit>
bool Mesh::traverse(const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax, double& t,
                    int& face, double& bu, double& bv) const {
    if (nodes_.empty()) return false;
    const cv::Vec3d inv(1.0 / d[0], 1.0 / d[1], 1.0 / d[2]);
    int stack[128];
    int sp = 0;
    stack[sp++] = 0;
    bool found = false;
    while (sp > 0) {
        const Node& n = nodes_[stack[--sp]];
        if (!rayBox(o, inv, n.lo, n.hi, tmin, tmax)) continue;
        if (n.count > 0) {
            for (int i = n.first; i < n.first + n.count; ++i) {
                const cv::Vec3i& tri = triangles_[order_[i]];
                double tt, u, v;
                if (rayTriangle(o, d, vertices_[tri[0]], vertices_[tri[1]], vertices_[tri[2]], tt,
                                u, v) &&
                    tt > tmin && tt < tmax) {
                    if (AnyHit) return true;
                    tmax = tt;
                    t = tt;
                    face = order_[i];
                    bu = u;
                    bv = v;
                    found = true;
                }
            }
        } else if (sp + 2 <= 128) {
            stack[sp++] = n.left;
            stack[sp++] = n.right;
        }
    }
    return found;
}

bool Mesh::intersect(const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax, double& t,
                     cv::Vec3d& normal) const {
    int face = -1;
    double u = 0, v = 0;
    if (!traverse<false>(o, d, tmin, tmax, t, face, u, v)) return false;
    const cv::Vec3i& tri = triangles_[face];
    cv::Vec3d n = (1 - u - v) * vertexNormals_[tri[0]] + u * vertexNormals_[tri[1]] +
                  v * vertexNormals_[tri[2]];
    const double l = cv::norm(n);
    if (l > 0) {
        normal = n / l;
    } else {
        normal = cv::normalize(
            (vertices_[tri[1]] - vertices_[tri[0]]).cross(vertices_[tri[2]] - vertices_[tri[0]]));
    }
    return true;
}

bool Mesh::occluded(const cv::Vec3d& o, const cv::Vec3d& d, double tmin, double tmax) const {
    double t;
    int face;
    double u, v;
    return traverse<true>(o, d, tmin, tmax, t, face, u, v);
}

// ---- readers -----------------------------------------------------------------------------

namespace {

void loadStl(const std::string& path, std::vector<cv::Vec3d>& V, std::vector<cv::Vec3i>& T) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw SimError("mesh file " + path + ": cannot be opened");
    std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    auto addTri = [&](const cv::Vec3d& a, const cv::Vec3d& b, const cv::Vec3d& c) {
        const int base = static_cast<int>(V.size());
        V.push_back(a);
        V.push_back(b);
        V.push_back(c);
        T.emplace_back(base, base + 1, base + 2);
    };
    // Binary STL: 80-byte header, uint32 count, 50 bytes per triangle. ASCII files also start
    // with "solid", so decide by the size the count implies.
    if (content.size() >= 84) {
        std::uint32_t n = 0;
        std::memcpy(&n, content.data() + 80, 4);
        if (content.size() == 84 + static_cast<size_t>(n) * 50) {
            for (std::uint32_t i = 0; i < n; ++i) {
                const char* p = content.data() + 84 + i * 50 + 12;
                float f[9];
                std::memcpy(f, p, sizeof f);
                addTri({f[0], f[1], f[2]}, {f[3], f[4], f[5]}, {f[6], f[7], f[8]});
            }
            return;
        }
    }
    std::istringstream s(content);
    std::string word;
    std::vector<cv::Vec3d> loop;
    while (s >> word) {
        if (word == "vertex") {
            cv::Vec3d p;
            if (!(s >> p[0] >> p[1] >> p[2]))
                throw SimError("mesh file " + path + ": malformed ASCII STL vertex");
            loop.push_back(p);
        } else if (word == "endloop") {
            if (loop.size() != 3) throw SimError("mesh file " + path + ": facet is not a triangle");
            addTri(loop[0], loop[1], loop[2]);
            loop.clear();
        }
    }
}

void loadObj(const std::string& path, std::vector<cv::Vec3d>& V, std::vector<cv::Vec3i>& T) {
    std::ifstream in(path);
    if (!in) throw SimError("mesh file " + path + ": cannot be opened");
    std::string line;
    int lineNo = 0;
    while (std::getline(in, line)) {
        ++lineNo;
        std::istringstream s(line);
        std::string tag;
        if (!(s >> tag)) continue;
        if (tag == "v") {
            cv::Vec3d p;
            if (!(s >> p[0] >> p[1] >> p[2]))
                throw SimError("mesh file " + path + ": line " + std::to_string(lineNo) +
                               ": malformed vertex");
            V.push_back(p);
        } else if (tag == "f") {
            std::vector<int> idx;
            std::string tok;
            while (s >> tok) {
                int i = 0;
                try {
                    i = std::stoi(tok.substr(0, tok.find('/')));
                } catch (const std::exception&) {
                    throw SimError("mesh file " + path + ": line " + std::to_string(lineNo) +
                                   ": malformed face");
                }
                idx.push_back(i > 0 ? i - 1 : static_cast<int>(V.size()) + i);
            }
            if (idx.size() < 3)
                throw SimError("mesh file " + path + ": line " + std::to_string(lineNo) +
                               ": face with fewer than 3 vertices");
            for (size_t k = 1; k + 1 < idx.size(); ++k) T.emplace_back(idx[0], idx[k], idx[k + 1]);
        }
    }
}

}  // namespace

std::shared_ptr<const Mesh> Mesh::load(const std::string& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw SimError("mesh file " + path + ": not found");
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    std::vector<cv::Vec3d> V;
    std::vector<cv::Vec3i> T;
    if (ext == ".ply")
        loadPlyMesh(path, V, T);
    else if (ext == ".stl")
        loadStl(path, V, T);
    else if (ext == ".obj")
        loadObj(path, V, T);
    else
        throw SimError("mesh file " + path + ": unsupported format '" + ext + "' (ply, stl, obj)");
    if (T.empty()) throw SimError("mesh file " + path + ": holds no triangles");
    for (const auto& p : V)
        if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
            throw SimError("mesh file " + path + ": non-finite vertex");
    try {
        return std::make_shared<const Mesh>(std::move(V), std::move(T));
    } catch (const SimError& e) {
        throw SimError("mesh file " + path + ": " + e.what());
    }
}

}  // namespace sl::sim
