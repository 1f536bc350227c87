#include "core/codec/phase_ripple.h"

#include <algorithm>
#include <cmath>

#include "core/util/shared_cache.h"

namespace sl::kernels {

namespace {

// The ripple's shape b''(θ) of a formula, at γ = 2.2 and scaled to a peak of 1, over one cycle
// (its sign and zero are all the correlation needs; the shape changes little with γ).
struct RippleShape {
    static constexpr int kBins = 1024;
    std::vector<float> t;
    explicit RippleShape(PhaseFormula f) : t(kBins) {
        const double h = 2 * CV_PI / kBins;
        auto bend = [&](double th) { return std::remainder(phaseThroughGamma(f, th, 2.2) - th, 2 * CV_PI); };
        std::vector<double> b2(kBins);
        for (int i = 0; i < kBins; ++i) {
            const double th = (i + 0.5) * h;
            b2[i] = (bend(th + h) - 2 * bend(th) + bend(th - h)) / (h * h);
        }
        const double peak = peakAt(f, 2.2);
        for (int i = 0; i < kBins; ++i) t[i] = static_cast<float>(peak > 0 ? b2[i] / peak : 0.0);
    }
    static const RippleShape& of(PhaseFormula f) {
        return sharedByKey<RippleShape>(static_cast<int>(f), [&] { return RippleShape(f); });
    }
    // max |b''(θ)| (radians) of the bend at γ.
    static double peakAt(PhaseFormula f, double gamma) {
        const double h = 2 * CV_PI / kBins;
        auto bend = [&](double th) { return std::remainder(phaseThroughGamma(f, th, gamma) - th, 2 * CV_PI); };
        double peak = 0;
        for (int i = 0; i < kBins; ++i) {
            const double th = (i + 0.5) * h;
            peak = std::max(peak, std::abs((bend(th + h) - 2 * bend(th) + bend(th - h)) / (h * h)));
        }
        return peak;
    }
};

// The ripple's amplitude after correcting the phases for γ: the least-squares coefficient k of
// r = u0 − ½(um + up) on the shape p = shape(ref), after removing from both a quadratic in the
// phase (a surface's curvature changes smoothly over it: a convex object's second differences
// share one sign, and where its phases cover only part of the shape's cycle the plain product
// would not average to zero). se: its standard error over the samples' blocks. The ripple also
// grows with the phase step (up − um)², but weighting by it trusts the steepest samples, the
// flanks of objects next to their edges, most: through the skull capture's geometry at γ = 2.2
// PhaseShift3Unwrap's median error was 2.5 px with that weight and is 1.3 px without.
double rippleCorrelation(const std::vector<RippleSample>& s, PhaseFormula f, double gamma, double& se) {
    const size_t n = s.size();
    std::vector<float> u(4 * n), tmp(4 * n);
    int blocks = 0;
    double refMean = 0;
    for (size_t i = 0; i < n; ++i) {
        u[4 * i] = s[i].um, u[4 * i + 1] = s[i].u0, u[4 * i + 2] = s[i].up, u[4 * i + 3] = s[i].ref;
        blocks = std::max(blocks, s[i].block + 1);
        refMean += s[i].ref;
    }
    refMean /= n;
    const GammaPhaseCorrection& corr = GammaPhaseCorrection::shared(gamma, f);
    if (corr.active()) bendCorrect(corr, u.data(), static_cast<int>(4 * n), tmp.data());
    const RippleShape& shape = RippleShape::of(f);
    // Columns: 1, t, t² (t: the phase about its mean), p; then r.
    std::vector<double> r(n), p(n), t(n);
    for (size_t i = 0; i < n; ++i) {
        r[i] = u[4 * i + 1] - 0.5 * (u[4 * i] + u[4 * i + 2]);
        const float ref = u[4 * i + 3];
        const int b = std::min(RippleShape::kBins - 1, static_cast<int>((ref - std::floor(ref)) * RippleShape::kBins));
        p[i] = shape.t[b];
        t[i] = ref - refMean;
    }
    // Normal equations of the nuisance part (1, t, t²), solved once for p and once for r.
    cv::Matx33d A = cv::Matx33d::zeros();
    cv::Vec3d bp(0, 0, 0), br(0, 0, 0);
    for (size_t i = 0; i < n; ++i) {
        const cv::Vec3d x(1.0, t[i], t[i] * t[i]);
        A += x * x.t();
        bp += x * p[i];
        br += x * r[i];
    }
    cv::Vec3d cp, cr;
    if (!cv::solve(A, bp, cp, cv::DECOMP_SVD) || !cv::solve(A, br, cr, cv::DECOMP_SVD)) {
        se = 1.0;
        return 0.0;
    }
    for (size_t i = 0; i < n; ++i) {
        const cv::Vec3d x(1.0, t[i], t[i] * t[i]);
        p[i] -= x.dot(cp);
        r[i] -= x.dot(cr);
    }
    double pp = 0, pr = 0;
    for (size_t i = 0; i < n; ++i) {
        pp += p[i] * p[i];
        pr += p[i] * r[i];
    }
    if (!(pp > 0)) {
        se = 1.0;
        return 0.0;
    }
    const double k = pr / pp;
    std::vector<double> blockSum(blocks, 0.0);
    for (size_t i = 0; i < n; ++i) blockSum[s[i].block] += p[i] * (r[i] - k * p[i]);
    double var = 0;
    for (double v : blockSum) var += v * v;
    se = std::sqrt(var) / pp;
    return k;
}

}  // namespace

void bendCorrect(const GammaPhaseCorrection& corr, float* u, int n, float* scratch) {
    for (int i = 0; i < n; ++i) scratch[i] = kTwoPi * (u[i] - std::floor(u[i]));
    corr.apply(scratch, n);
    for (int i = 0; i < n; ++i) {
        float d = scratch[i] / kTwoPi - (u[i] - std::floor(u[i]));
        d -= std::nearbyint(d);
        u[i] += d;
    }
}

namespace {

// The samples whose second difference a bend could explain: |r| at most the largest ripple of
// any γ up to 3 for their phase step, plus five robust standard deviations of r (noise). A
// depth edge inside a sample's span, or a mixed pixel, gives a far larger r, and a few of them
// would decide the estimate. Dim pixels, whose phase noise is many times the others' (the
// step to the neighbour across, |ref − u0|, is over 4 times its median), are left out too:
// with a scene's edges and shadows among them, they biased the estimate of a linear projector
// seven standard errors away from zero on the skull capture's geometry.
std::vector<RippleSample> smoothSamples(const std::vector<RippleSample>& s, PhaseFormula f) {
    // r ≈ −½·b''·Δ² in cycles, with Δ = (up − um)/2 the step over d and b'' in cycles per
    // cycle² (2π times its value in radians): |r| ≤ (π/4)·max|b''(θ)|·(up − um)².
    const double c = CV_PI / 4 * RippleShape::peakAt(f, 3.0);
    auto median = [](std::vector<float> v) {
        std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
        return static_cast<double>(v[v.size() / 2]);
    };
    std::vector<float> dev(s.size()), across(s.size()), span(s.size());
    for (size_t i = 0; i < s.size(); ++i) {
        dev[i] = std::fabs(s[i].u0 - 0.5f * (s[i].um + s[i].up));
        across[i] = std::fabs(s[i].ref - s[i].u0);
        span[i] = std::fabs(s[i].up - s[i].um);
    }
    const double noise = 5 * 1.4826 * median(dev), step = 4 * median(across), wide = 2.5 * median(span);
    std::vector<RippleSample> kept;
    kept.reserve(s.size());
    for (const RippleSample& x : s) {
        const double r = x.u0 - 0.5 * (x.um + x.up), du = x.up - x.um;
        if (std::fabs(r) <= c * du * du + noise && std::fabs(x.ref - x.u0) <= step && std::fabs(du) <= wide)
            kept.push_back(x);
    }
    return kept;
}

}  // namespace

// Below this the estimate is not trusted: textured real scenes of a linear projector (the
// calibration boards' rows) showed ripples of γ = 1.07–1.13 at five to six standard errors,
// though their cue and fine phases agree to 0.5 px in every harmonic a bend would have.
constexpr double kMinGamma = 1.3;

double rippleGamma(const std::vector<RippleSample>& all, PhaseFormula f) {
    if (all.size() < 1000) return 1.0;
    const std::vector<RippleSample> s = smoothSamples(all, f);
    if (s.size() < 1000) return 1.0;
    double se = 0;
    const double c1 = rippleCorrelation(s, f, 1.0, se);
    if (!(std::fabs(c1) >= 5 * se)) return 1.0;
    double g0 = 1.0, c0 = c1;
    for (int t = 11; t <= 30; ++t) {
        const double g = t / 10.0, c = rippleCorrelation(s, f, g, se);
        if ((c > 0) != (c1 > 0)) {
            const double cross = g0 + (g - g0) * c0 / (c0 - c);  // linear between the tenths
            return cross < kMinGamma ? 1.0 : std::round(cross * 100) / 100;
        }
        g0 = g, c0 = c;
    }
    return 1.0;
}

namespace {

constexpr int kOnePeriodStep = 32;  // d, camera pixels
constexpr int kBlockSize = 128;     // px, for the standard error

// Samples along x (alongX) or y of every 16th line and 4th pixel: the coordinate in cycles at
// ±d and at the pixel, the neighbour across the line as reference; visited in row order for
// either axis. `spread`: the mean |u(+d) − u(−d)|, which says along which axis the phase runs.
std::vector<RippleSample> onePeriodSample(const cv::Mat& coord, const cv::Mat& mask, double length, bool alongX,
                                          double& spread) {
    std::vector<RippleSample> s;
    const int w = coord.cols, h = coord.rows, d = kOnePeriodStep;
    const int blocksPerRow = w / kBlockSize + 1;
    // Offsets of the neighbours at ±d and of the reference, in pixels of the row-major maps.
    const long along = alongX ? 1 : w, across = alongX ? w : 1;
    const int x0 = alongX ? d : 8, xStep = alongX ? 4 : 16, x1 = alongX ? w - d : w - 1;
    const int y0 = alongX ? 8 : d, yStep = alongX ? 16 : 4, y1 = alongX ? h - 1 : h - d;
    const float inv = static_cast<float>(1.0 / length);
    const float* c = coord.ptr<float>();
    const uchar* m = mask.ptr<uchar>();
    CV_Assert(coord.isContinuous() && mask.isContinuous());
    double sum = 0;
    for (int y = y0; y < y1; y += yStep)
        for (int x = x0; x < x1; x += xStep) {
            const long i = static_cast<long>(y) * w + x;
            if (!m[i] || !m[i - d * along] || !m[i + d * along] || !m[i + across]) continue;
            const RippleSample r{c[i - d * along] * inv, c[i] * inv, c[i + d * along] * inv, c[i + across] * inv,
                                 (y / kBlockSize) * blocksPerRow + x / kBlockSize};
            if (std::fabs(r.up - r.um) >= 0.25f || std::fabs(r.ref - r.u0) >= 0.05f) continue;
            sum += std::fabs(r.up - r.um);
            s.push_back(r);
        }
    spread = s.empty() ? 0.0 : sum / s.size();
    return s;
}

}  // namespace

double correctOnePeriodGamma(cv::Mat& coord, const cv::Mat& mask, double length, PhaseFormula formula) {
    CV_Assert(coord.type() == CV_32F && mask.type() == CV_8U && coord.size() == mask.size());
    double spreadX = 0, spreadY = 0;
    std::vector<RippleSample> sx = onePeriodSample(coord, mask, length, true, spreadX);
    std::vector<RippleSample> sy = onePeriodSample(coord, mask, length, false, spreadY);
    const double gamma = rippleGamma(spreadX >= spreadY ? sx : sy, formula);
    const GammaPhaseCorrection& corr = GammaPhaseCorrection::shared(gamma, formula);
    if (!corr.active()) return 1.0;
    const int w = coord.cols;
    const float toPhase = static_cast<float>(kTwoPi / length), toCoord = static_cast<float>(length / kTwoPi);
    forRows(coord.rows, [&](int r0, int r1) {
        std::vector<float> t(w);
        for (int y = r0; y < r1; ++y) {
            float* c = coord.ptr<float>(y);
            const uchar* m = mask.ptr<uchar>(y);
            for (int x = 0; x < w; ++x) t[x] = m[x] ? std::min(std::max(c[x] * toPhase, 0.f), 0.9999999f * kTwoPi) : 0.f;
            corr.apply(t.data(), w);
            for (int x = 0; x < w; ++x)
                if (m[x]) c[x] = t[x] * toCoord;
        }
    });
    return gamma;
}

}  // namespace sl::kernels
