#include "core/calibration/projector_mapping.h"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>

#include "core/error.h"

namespace sl {

ProjectorMappingMethod parseMappingMethod(const std::string& t) {
    if (t == "homography" || t == "homographies") return ProjectorMappingMethod::LocalHomography;
    if (t == "rbf") return ProjectorMappingMethod::Rbf;
    throw CalibrationError("unknown projector mapping method '" + t +
                           "' (expected homography or rbf)");
}

RobustFit parseRobustFit(const std::string& t) {
    if (t == "lmeds") return RobustFit::LMedS;
    if (t == "ransac") return RobustFit::Ransac;
    if (t == "lsq" || t == "least-squares") return RobustFit::LeastSquares;
    throw CalibrationError("unknown robust fit '" + t + "' (expected lmeds, ransac or lsq)");
}

std::string toString(ProjectorMappingMethod m) {
    return m == ProjectorMappingMethod::Rbf ? "rbf" : "homography";
}

std::string toString(RobustFit f) {
    switch (f) {
        case RobustFit::LMedS: return "lmeds";
        case RobustFit::Ransac: return "ransac";
        case RobustFit::LeastSquares: return "lsq";
    }
    return "?";
}

namespace {

// Collects the valid window pixels around q: camera (u, v) and projector (up, vp).
void gather(const DecodedMaps& m, cv::Point2f q, double radius, std::vector<cv::Point2f>& cam,
            std::vector<cv::Point2f>& proj) {
    cam.clear();
    proj.clear();
    const int w = m.up.cols, h = m.up.rows;
    const int r = int(std::ceil(radius));
    const int x0 = std::max(0, int(std::floor(q.x)) - r), x1 = std::min(w - 1, int(std::ceil(q.x)) + r);
    const int y0 = std::max(0, int(std::floor(q.y)) - r), y1 = std::min(h - 1, int(std::ceil(q.y)) + r);
    const double r2 = radius * radius;
    for (int v = y0; v <= y1; ++v) {
        const float* up = m.up.ptr<float>(v);
        const float* vp = m.vp.ptr<float>(v);
        const uchar* mk = m.mask.ptr<uchar>(v);
        const double dy = v - q.y;
        for (int u = x0; u <= x1; ++u) {
            const double dx = u - q.x;
            if (dx * dx + dy * dy >= r2 || !mk[u]) continue;
            if (!std::isfinite(up[u]) || !std::isfinite(vp[u])) continue;
            cam.emplace_back(float(u), float(v));
            proj.emplace_back(up[u], vp[u]);
        }
    }
}

std::optional<cv::Point2f> fitHomography(const std::vector<cv::Point2f>& cam,
                                         const std::vector<cv::Point2f>& proj, cv::Point2f q,
                                         const ProjectorMappingOptions& o) {
    // Centre the camera coordinates on q for conditioning; H then maps q to H·(0,0,1).
    std::vector<cv::Point2f> c(cam.size());
    for (size_t i = 0; i < cam.size(); ++i) c[i] = cam[i] - q;
    cv::Mat inl;
    int method = 0;
    if (o.robust == RobustFit::LMedS) method = cv::LMEDS;
    if (o.robust == RobustFit::Ransac) method = cv::RANSAC;
    cv::Mat H = cv::findHomography(c, proj, method, o.ransacThreshold, inl);
    if (H.empty()) return std::nullopt;
    if (method != 0) {
        const double frac = cv::countNonZero(inl) / double(cam.size());
        if (frac < o.minInlierFraction) return std::nullopt;
    }
    const double w = H.at<double>(2, 2);
    if (!(std::abs(w) > 1e-12)) return std::nullopt;
    const cv::Point2f p(float(H.at<double>(0, 2) / w), float(H.at<double>(1, 2) / w));
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return std::nullopt;
    return p;
}

std::optional<cv::Point2f> fitRbf(const std::vector<cv::Point2f>& cam,
                                  const std::vector<cv::Point2f>& proj, cv::Point2f q,
                                  const ProjectorMappingOptions& o) {
    const int n = int(cam.size());
    // [Psi + lambda I, P; P^T, 0] [w; a] = [f; 0], P = [1, u, v] (centred on q).
    cv::Mat A = cv::Mat::zeros(n + 3, n + 3, CV_64F), b = cv::Mat::zeros(n + 3, 2, CV_64F);
    for (int i = 0; i < n; ++i) {
        double* Ai = A.ptr<double>(i);
        for (int j = 0; j < n; ++j) {
            const double dx = cam[i].x - cam[j].x, dy = cam[i].y - cam[j].y;
            Ai[j] = std::exp(-o.rbfShape * (dx * dx + dy * dy));
        }
        Ai[i] += o.rbfLambda;
        const double u = cam[i].x - q.x, v = cam[i].y - q.y;
        Ai[n] = 1;
        Ai[n + 1] = u;
        Ai[n + 2] = v;
        A.at<double>(n, i) = 1;
        A.at<double>(n + 1, i) = u;
        A.at<double>(n + 2, i) = v;
        b.at<double>(i, 0) = proj[i].x;
        b.at<double>(i, 1) = proj[i].y;
    }
    cv::Mat x;
    if (!cv::solve(A, b, x, cv::DECOMP_LU)) return std::nullopt;
    double px = x.at<double>(n, 0), py = x.at<double>(n, 1);  // affine term at q (u = v = 0)
    for (int i = 0; i < n; ++i) {
        const double dx = cam[i].x - q.x, dy = cam[i].y - q.y;
        const double k = std::exp(-o.rbfShape * (dx * dx + dy * dy));
        px += k * x.at<double>(i, 0);
        py += k * x.at<double>(i, 1);
    }
    if (!std::isfinite(px) || !std::isfinite(py)) return std::nullopt;
    return cv::Point2f(float(px), float(py));
}

}  // namespace

std::vector<std::optional<cv::Point2f>> mapToProjector(const DecodedMaps& maps,
                                                       const std::vector<cv::Point2f>& points,
                                                       const ProjectorMappingOptions& o) {
    if (maps.up.empty() || maps.vp.empty() || maps.mask.empty())
        throw CalibrationError("projector mapping needs both up and vp (decode both directions)");
    if (maps.up.type() != CV_32F || maps.vp.type() != CV_32F || maps.mask.type() != CV_8U ||
        maps.up.size() != maps.mask.size() || maps.vp.size() != maps.mask.size())
        throw CalibrationError("projector mapping: up/vp must be CV_32F and mask CV_8U of one size");
    if (!(o.windowRadius >= 1.5)) throw CalibrationError("projector mapping: window radius < 1.5 px");
    std::vector<std::optional<cv::Point2f>> out(points.size());
    cv::parallel_for_(cv::Range(0, int(points.size())), [&](const cv::Range& range) {
        std::vector<cv::Point2f> cam, proj;
        for (int i = range.start; i < range.end; ++i) {
            const cv::Point2f q = points[size_t(i)];
            if (!std::isfinite(q.x) || !std::isfinite(q.y)) continue;
            gather(maps, q, o.windowRadius, cam, proj);
            if (int(cam.size()) < std::max(o.minPixels, 5)) continue;
            out[size_t(i)] = o.method == ProjectorMappingMethod::Rbf ? fitRbf(cam, proj, q, o)
                                                                     : fitHomography(cam, proj, q, o);
        }
    });
    return out;
}

}  // namespace sl
