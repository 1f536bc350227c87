#include "core/calibration/target.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace sl {

TargetType parseTargetType(const std::string& text) {
    std::string t = text;
    std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
    if (t == "checkerboard" || t == "checkers" || t == "chessboard") return TargetType::Checkerboard;
    if (t == "circles") return TargetType::Circles;
    if (t == "acircles" || t == "asymmetric-circles") return TargetType::AsymmetricCircles;
    throw CalibrationError("unknown calibration target '" + text +
                           "' (expected checkerboard, circles or acircles)");
}

std::string toString(TargetType t) {
    switch (t) {
        case TargetType::Checkerboard: return "checkerboard";
        case TargetType::Circles: return "circles";
        case TargetType::AsymmetricCircles: return "acircles";
    }
    return "?";
}

void TargetSpec::validate() const {
    if (rows < 2 || cols < 2 || rows * cols < 6)
        throw CalibrationError("calibration target: " + std::to_string(rows) + "x" +
                               std::to_string(cols) +
                               " is too small (need at least 2 rows, 2 columns and 6 points)");
    if (!(spacing > 0) || !std::isfinite(spacing))
        throw CalibrationError("calibration target: spacing must be positive");
}

cv::Point3f TargetSpec::objectPoint(int r, int c) const {
    const double s = spacing;
    if (type == TargetType::AsymmetricCircles)
        return {float((2 * c + (r & 1)) * s), float(r * s), 0.f};
    return {float(c * s), float(r * s), 0.f};
}

std::string TargetSpec::describe() const {
    std::ostringstream o;
    o << toString(type) << ' ' << rows << 'x' << cols
      << (type == TargetType::Checkerboard ? " inner corners, " : " circles, ") << spacing
      << " mm";
    return o.str();
}

namespace {

double cross2(cv::Point2f a, cv::Point2f b) { return double(a.x) * b.y - double(a.y) * b.x; }

// Chooses, among the re-indexings the grid's symmetry allows, the one of the ordering rule
// (columns along +x as far as possible, board normal away from the camera). `pts` is row-major
// rows x cols; on return it may describe a cols x rows grid (square grids only).
void canonicalise(std::vector<cv::Point2f>& pts, int& rows, int& cols) {
    struct Variant {
        bool transpose, flipR, flipC;
    };
    std::vector<Variant> variants;
    for (int t = 0; t < (rows == cols ? 2 : 1); ++t)
        for (int fr = 0; fr < 2; ++fr)
            for (int fc = 0; fc < 2; ++fc) variants.push_back({t == 1, fr == 1, fc == 1});
    auto at = [&](const Variant& v, int r, int c) {
        int rr = v.transpose ? c : r, cc = v.transpose ? r : c;
        if (v.flipR) rr = rows - 1 - rr;
        if (v.flipC) cc = cols - 1 - cc;
        return pts[size_t(rr) * cols + cc];
    };
    double best = -1e9;
    const Variant* chosen = nullptr;
    for (const auto& v : variants) {
        const int R = v.transpose ? cols : rows, C = v.transpose ? rows : cols;
        cv::Point2f xd(0, 0), yd(0, 0);
        for (int r = 0; r < R; ++r) xd += at(v, r, C - 1) - at(v, r, 0);
        for (int c = 0; c < C; ++c) yd += at(v, R - 1, c) - at(v, 0, c);
        // Image y points down, so x × y > 0 means the board normal points away from the camera.
        if (cross2(xd, yd) <= 0) continue;
        const double score = xd.x / (std::hypot(xd.x, xd.y) + 1e-12);
        if (score > best + 1e-9) {
            best = score;
            chosen = &v;
        }
    }
    if (!chosen) return;  // degenerate (collinear) detection: leave as found
    const Variant v = *chosen;
    const int R = v.transpose ? cols : rows, C = v.transpose ? rows : cols;
    std::vector<cv::Point2f> out;
    out.reserve(pts.size());
    for (int r = 0; r < R; ++r)
        for (int c = 0; c < C; ++c) out.push_back(at(v, r, c));
    pts.swap(out);
    rows = R;
    cols = C;
}

void fillFullGrid(TargetDetection& d, const TargetSpec& spec, std::vector<cv::Point2f> pts,
                  int rows, int cols, bool canonical) {
    if (canonical) canonicalise(pts, rows, cols);
    TargetSpec layout = spec;
    layout.rows = rows;
    layout.cols = cols;
    d.found = true;
    d.imagePoints = std::move(pts);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            d.row.push_back(r);
            d.col.push_back(c);
            d.objectPoints.push_back(layout.objectPoint(r, c));
        }
}

cv::Mat toGray8(const cv::Mat& img) {
    cv::Mat g;
    if (img.channels() == 3)
        cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
    else
        g = img;
    if (g.depth() != CV_8U) {
        cv::Mat t;
        cv::normalize(g, t, 0, 255, cv::NORM_MINMAX, CV_8U);
        g = t;
    }
    return g;
}

// Stretches the grey range so that dim captures (maximum ~140) look like bright ones to the
// fixed-threshold parts of the detectors.
cv::Mat stretch(const cv::Mat& g) {
    int hist[256] = {0};
    for (int y = 0; y < g.rows; ++y) {
        const uchar* p = g.ptr<uchar>(y);
        for (int x = 0; x < g.cols; ++x) ++hist[p[x]];
    }
    const double total = double(g.total());
    int hi = 255;
    double acc = 0;
    for (int v = 255; v > 0; --v) {
        acc += hist[v];
        if (acc >= 0.002 * total) {
            hi = v;
            break;
        }
    }
    if (hi >= 250 || hi < 8) return g;
    cv::Mat out;
    g.convertTo(out, CV_8U, 255.0 / hi);
    return out;
}

bool findCorners(const cv::Mat& img, cv::Size ps, bool sector, std::vector<cv::Point2f>& c) {
    c.clear();
    if (sector && cv::findChessboardCornersSB(img, ps, c, cv::CALIB_CB_NORMALIZE_IMAGE)) return true;
    c.clear();
    if (cv::findChessboardCorners(img, ps, c, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
        return true;
    c.clear();
    return sector && cv::findChessboardCornersSB(
                         img, ps, c, cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE);
}

// Finds the corners on a half-size copy of large images (the detectors' cost grows fast with
// resolution and a 70 px square is still 35 px there), then refines them at full resolution
// with cornerSubPix in a window of about 1/8 of the corner spacing.
bool detectCheckerboard(const cv::Mat& img, const TargetSpec& spec, int rows, int cols,
                        std::vector<cv::Point2f>& corners) {
    const cv::Size ps(cols, rows);
    bool ok = false;
    if (img.cols > 1000 || img.rows > 1000) {
        cv::Mat half;
        cv::resize(img, half, {}, 0.5, 0.5, cv::INTER_AREA);
        ok = findCorners(half, ps, spec.sectorDetector, corners);
        if (ok)
            for (auto& p : corners) p = p * 2.f + cv::Point2f(0.5f, 0.5f);
    } else {
        ok = findCorners(img, ps, spec.sectorDetector, corners);
    }
    if (!ok) return false;
    double minDist = 1e9;
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c + 1 < cols; ++c)
            minDist = std::min<double>(
                minDist, cv::norm(corners[size_t(r) * cols + c + 1] - corners[size_t(r) * cols + c]));
    const int win = std::clamp(int(minDist / 8), 3, 12);
    cv::cornerSubPix(img, corners, cv::Size(win, win), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
    return true;
}

cv::Ptr<cv::SimpleBlobDetector> blobDetector(const cv::Mat& img, const TargetSpec& spec, int color) {
    cv::SimpleBlobDetector::Params p;
    p.filterByColor = true;
    p.blobColor = uchar(color);
    p.minThreshold = 20;
    p.maxThreshold = 230;
    p.thresholdStep = 10;
    p.filterByArea = true;
    p.minArea = 12;
    p.maxArea = float(double(img.total()) / std::max(1, spec.rows * spec.cols));
    p.filterByCircularity = true;
    p.minCircularity = 0.6f;
    p.filterByInertia = true;
    p.minInertiaRatio = 0.1f;
    p.filterByConvexity = true;
    p.minConvexity = 0.85f;
    return cv::SimpleBlobDetector::create(p);
}

// Partial symmetric/asymmetric circle grid: grows a lattice from every blob through its nearest
// neighbours and keeps the largest consistent one. Grid coordinates are integer lattice steps.
struct Lattice {
    std::vector<int> blob;
    std::vector<cv::Point> node;
};

Lattice growLattice(const std::vector<cv::Point2f>& c, int seed) {
    Lattice best;
    const int n = int(c.size());
    // Four nearest neighbours of the seed give the two lattice vectors.
    std::vector<std::pair<double, int>> nb;
    for (int j = 0; j < n; ++j)
        if (j != seed) nb.push_back({cv::norm(c[j] - c[seed]), j});
    if (nb.size() < 4) return best;
    std::partial_sort(nb.begin(), nb.begin() + 4, nb.end());
    cv::Point2f v[4];
    for (int k = 0; k < 4; ++k) v[k] = c[nb[k].second] - c[seed];
    // Pair opposite neighbours: the one most anti-parallel to v[0] is its opposite.
    int opp = 1;
    double most = 1e9;
    for (int k = 1; k < 4; ++k) {
        const double d = v[0].dot(v[k]) / (cv::norm(v[0]) * cv::norm(v[k]));
        if (d < most) {
            most = d;
            opp = k;
        }
    }
    int o1 = -1, o2 = -1;
    for (int k = 1; k < 4; ++k)
        if (k != opp) (o1 < 0 ? o1 : o2) = k;
    const double r1 = cv::norm(v[0]), r2 = cv::norm(v[o1]);
    if (most > -0.9 || v[o1].dot(v[o2]) / (r2 * cv::norm(v[o2])) > -0.9) return best;
    if (std::abs(v[0].dot(v[o1])) / (r1 * r2) > 0.5) return best;  // not a cross
    const cv::Point2f a0 = 0.5f * (v[0] - v[opp]), b0 = 0.5f * (v[o1] - v[o2]);

    std::map<std::pair<int, int>, int> at;  // node -> index into best
    std::vector<cv::Point2f> ax, bx;        // local lattice vectors per accepted node
    std::vector<char> used(size_t(n), 0);
    std::deque<int> queue;
    auto accept = [&](int blob, cv::Point node, cv::Point2f a, cv::Point2f b) {
        at[{node.x, node.y}] = int(best.blob.size());
        best.blob.push_back(blob);
        best.node.push_back(node);
        ax.push_back(a);
        bx.push_back(b);
        used[size_t(blob)] = 1;
        queue.push_back(int(best.blob.size()) - 1);
    };
    accept(seed, {0, 0}, a0, b0);
    while (!queue.empty()) {
        const int i = queue.front();
        queue.pop_front();
        const cv::Point2f p = c[best.blob[size_t(i)]];
        const cv::Point nd = best.node[size_t(i)];
        const cv::Point2f a = ax[size_t(i)], b = bx[size_t(i)];
        const cv::Point steps[4] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
        for (const auto& s : steps) {
            const cv::Point q = nd + s;
            if (at.count({q.x, q.y})) continue;
            const cv::Point2f pred = p + float(s.x) * a + float(s.y) * b;
            const double tol = 0.3 * std::min(cv::norm(a), cv::norm(b));
            int hit = -1;
            double hd = tol;
            for (int j = 0; j < n; ++j) {
                if (used[size_t(j)]) continue;
                const double d = cv::norm(c[j] - pred);
                if (d < hd) {
                    hd = d;
                    hit = j;
                }
            }
            if (hit < 0) continue;
            // Update the lattice vector along the step from the observed position (follows
            // perspective), keep the other.
            const cv::Point2f step = c[hit] - p;
            cv::Point2f na = a, nb2 = b;
            if (s.x != 0) na = float(s.x) * step;
            else nb2 = float(s.y) * step;
            accept(hit, q, na, nb2);
        }
    }
    return best;
}

bool detectPartialCircles(const std::vector<cv::KeyPoint>& kps, cv::Size imageSize,
                          const TargetSpec& spec, TargetDetection& d) {
    // Circles cut by the image border have biased centres: drop those closer than r + 3 px.
    std::vector<cv::Point2f> c;
    for (const auto& k : kps) {
        const float m = 0.5f * k.size + 3.f;
        if (k.pt.x >= m && k.pt.y >= m && k.pt.x < imageSize.width - m && k.pt.y < imageSize.height - m)
            c.push_back(k.pt);
    }
    if (int(c.size()) < spec.minPartialPoints) return false;
    Lattice best;
    for (int s = 0; s < int(c.size()); ++s) {
        Lattice l = growLattice(c, s);
        if (l.blob.size() > best.blob.size()) best = std::move(l);
        if (int(best.blob.size()) >= spec.rows * spec.cols) break;
    }
    if (int(best.blob.size()) < spec.minPartialPoints) return false;
    // Verify with a global homography lattice -> image; drop nodes that disagree.
    std::vector<cv::Point2f> src, dst;
    for (size_t i = 0; i < best.blob.size(); ++i) {
        src.emplace_back(float(best.node[i].x), float(best.node[i].y));
        dst.push_back(c[size_t(best.blob[i])]);
    }
    std::vector<uchar> inl;
    cv::Mat H = cv::findHomography(src, dst, cv::RANSAC, 3.0, inl);
    if (H.empty()) return false;
    // Lattice axes in the image at the centroid: choose the ordering rule's orientation.
    cv::Point2f cen(0, 0);
    for (auto p : src) cen += p;
    cen *= 1.0f / float(src.size());
    auto mapPt = [&](cv::Point2f p) {
        std::vector<cv::Point2f> in{p}, out;
        cv::perspectiveTransform(in, out, H);
        return out[0];
    };
    const cv::Point2f o = mapPt(cen), ex = mapPt(cen + cv::Point2f(1, 0)) - o,
                      ey = mapPt(cen + cv::Point2f(0, 1)) - o;
    // Candidate axis assignments (lattice x or y as board x, each with a sign).
    struct Axes {
        int sx, sy;
        bool swap;
    };
    Axes pick{1, 1, false};
    double bestScore = -1e9;
    for (int sw = 0; sw < 2; ++sw)
        for (int sx = -1; sx <= 1; sx += 2)
            for (int sy = -1; sy <= 1; sy += 2) {
                const cv::Point2f bx = float(sx) * (sw ? ey : ex), by = float(sy) * (sw ? ex : ey);
                if (cross2(bx, by) <= 0) continue;
                const double score = bx.x / (std::hypot(bx.x, bx.y) + 1e-12);
                if (score > bestScore) {
                    bestScore = score;
                    pick = {sx, sy, sw == 1};
                }
            }
    std::vector<cv::Point> nodes;
    std::vector<cv::Point2f> pts;
    int minX = 1 << 30, minY = 1 << 30, maxX = -(1 << 30), maxY = -(1 << 30);
    for (size_t i = 0; i < best.blob.size(); ++i) {
        if (!inl[i]) continue;
        const cv::Point n = best.node[i];
        cv::Point q = pick.swap ? cv::Point(pick.sx * n.y, pick.sy * n.x)
                                : cv::Point(pick.sx * n.x, pick.sy * n.y);
        nodes.push_back(q);
        pts.push_back(dst[i]);
        minX = std::min(minX, q.x);
        minY = std::min(minY, q.y);
        maxX = std::max(maxX, q.x);
        maxY = std::max(maxY, q.y);
    }
    const int spanX = maxX - minX + 1, spanY = maxY - minY + 1;
    if (int(pts.size()) < spec.minPartialPoints || spanX < 3 || spanY < 3) return false;
    // The lattice of an asymmetric grid is the square lattice turned by 45°: its steps are the
    // diagonals (±1, ±1) of the row/column layout.
    const bool asym = spec.type == TargetType::AsymmetricCircles;
    const int maxDim = std::max(spec.rows, spec.cols) * (asym ? 2 : 1);
    if (spanX > maxDim || spanY > maxDim) return false;
    // Sort row by row for the documented ordering.
    std::vector<size_t> order(pts.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
        return nodes[a].y != nodes[b].y ? nodes[a].y < nodes[b].y : nodes[a].x < nodes[b].x;
    });
    d = TargetDetection{};
    d.found = true;
    d.partial = true;
    for (size_t i : order) {
        const int gx = nodes[i].x - minX, gy = nodes[i].y - minY;
        d.imagePoints.push_back(pts[i]);
        d.row.push_back(gy);
        d.col.push_back(gx);
        if (asym) {
            const double h = spec.spacing * std::sqrt(2.0);  // lattice step along a diagonal
            d.objectPoints.emplace_back(float(gx * h), float(gy * h), 0.f);
        } else {
            d.objectPoints.emplace_back(float(gx * spec.spacing), float(gy * spec.spacing), 0.f);
        }
    }
    std::ostringstream m;
    m << "partial grid: " << pts.size() << " of " << spec.rows * spec.cols << " circles";
    d.message = m.str();
    return true;
}

bool detectCircles(const cv::Mat& img, const TargetSpec& spec, int rows, int cols,
                   std::vector<cv::Point2f>& centres, std::vector<cv::KeyPoint>* blobs) {
    const int flags = spec.type == TargetType::AsymmetricCircles ? cv::CALIB_CB_ASYMMETRIC_GRID
                                                                 : cv::CALIB_CB_SYMMETRIC_GRID;
    size_t mostBlobs = 0;
    for (int color : {255, 0}) {
        auto det = blobDetector(img, spec, color);
        centres.clear();
        if (cv::findCirclesGrid(img, cv::Size(cols, rows), centres, flags, det)) return true;
        if (blobs) {
            std::vector<cv::KeyPoint> k;
            det->detect(img, k);
            if (k.size() > mostBlobs) {
                mostBlobs = k.size();
                *blobs = std::move(k);
            }
        }
    }
    return false;
}

}  // namespace

TargetDetection detectTarget(const cv::Mat& shadingIn, const TargetSpec& spec) {
    spec.validate();
    TargetDetection d;
    if (shadingIn.empty()) {
        d.message = "empty shading image";
        return d;
    }
    const cv::Mat img = stretch(toGray8(shadingIn));
    const int R = spec.rows, C = spec.cols;
    std::ostringstream given;
    given << R << "x" << C;

    std::vector<cv::Point2f> pts;
    if (spec.type == TargetType::Checkerboard) {
        if (detectCheckerboard(img, spec, R, C, pts)) {
            fillFullGrid(d, spec, pts, R, C, true);
            return d;
        }
        // No retry with rows and cols exchanged: the detectors find a board in any rotation,
        // so a 9x13 board is also a 13x9 board turned by 90° and the ordering rule handles it.
        d.message = "no " + given.str() + " checkerboard found in the shading image";
        return d;
    }

    std::vector<cv::KeyPoint> blobs;
    const bool sym = spec.type == TargetType::Circles;
    if (detectCircles(img, spec, R, C, pts, &blobs)) {
        fillFullGrid(d, spec, pts, R, C, sym);
        return d;
    }
    if (R != C && detectCircles(img, spec, C, R, pts, nullptr)) {
        fillFullGrid(d, spec, pts, C, R, sym);
        d.swapped = true;
        d.message = "grid found only as " + std::to_string(C) + "x" + std::to_string(R) +
                    " (rows and cols exchanged relative to the given " + given.str() + ")";
        return d;
    }
    if (spec.allowPartial && detectPartialCircles(blobs, img.size(), spec, d)) return d;
    d.message = "no " + given.str() + " " + toString(spec.type) + " grid found (" +
                std::to_string(blobs.size()) + " blobs)";
    return d;
}

}  // namespace sl
