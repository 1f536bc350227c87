#include "core/codec/phase_ripple.h"

#include <algorithm>
#include <cmath>

#include "core/util/shared_cache.h"

namespace sl::kernels {

namespace {

// b''(θ) (radians) of a formula's bend at γ, at the centres of `bins` equal steps of the cycle.
std::vector<double> bendCurvature(PhaseFormula f, double gamma, int bins) {
    const double h = 2 * CV_PI / bins;
    auto bend = [&](double th) { return std::remainder(phaseThroughGamma(f, th, gamma) - th, 2 * CV_PI); };
    std::vector<double> b2(bins);
    for (int i = 0; i < bins; ++i) {
        const double th = (i + 0.5) * h;
        b2[i] = (bend(th + h) - 2 * bend(th) + bend(th - h)) / (h * h);
    }
    return b2;
}

double peakOf(const std::vector<double>& v) {
    double peak = 0;
    for (double x : v) peak = std::max(peak, std::abs(x));
    return peak;
}

// The ripple's shape b''(θ) of a formula, at γ = 2.2 and scaled to a peak of 1, over one cycle
// (its sign and zero are all the correlation needs; the shape changes little with γ).
struct RippleShape {
    static constexpr int kBins = 1024;
    std::vector<float> t;
    double peak3 = 0;  // max |b''(θ)| of the bend at γ = 3, the strongest the estimate considers
    explicit RippleShape(PhaseFormula f) : t(kBins) {
        const std::vector<double> b2 = bendCurvature(f, 2.2, kBins);
        const double peak = peakOf(b2);
        for (int i = 0; i < kBins; ++i) t[i] = static_cast<float>(peak > 0 ? b2[i] / peak : 0.0);
        peak3 = peakOf(bendCurvature(f, 3.0, kBins));
    }
    static const RippleShape& of(PhaseFormula f) {
        return sharedByKey<RippleShape>(static_cast<int>(f), [&] { return RippleShape(f); });
    }
};

// The ripple's amplitude after correcting the phases for γ: the least-squares coefficient k of
// r = u0 − ½(um + up) on the shape p = shape(ref), after removing from both a quadratic in the
// phase (a surface's curvature changes smoothly over it: a convex object's second differences
// share one sign, and where its phases cover only part of the shape's cycle the plain product
// would not average to zero), by weighted least squares over the samples' blocks (below). se:
// its standard error over those blocks. The ripple also grows with the phase step (up − um)²,
// but weighting by it trusts the steepest samples, the flanks of objects next to their edges,
// most: through the skull capture's geometry at γ = 2.2 PhaseShift3Unwrap's median error was
// 2.5 px with that weight and is 1.3 px without.
double rippleCorrelation(const std::vector<RippleSample>& s, PhaseFormula f, double gamma, double& se) {
    const size_t n = s.size();
    int blocks = 0;
    double refMean = 0;
    for (const RippleSample& x : s) {
        blocks = std::max(blocks, x.block + 1);
        refMean += x.ref;
    }
    refMean /= n;
    // The phases (um, u0, up, ref per sample), corrected for γ (none to correct at γ = 1).
    std::vector<float> u(4 * n);
    for (size_t i = 0; i < n; ++i)
        u[4 * i] = s[i].um, u[4 * i + 1] = s[i].u0, u[4 * i + 2] = s[i].up, u[4 * i + 3] = s[i].ref;
    const GammaPhaseCorrection& corr = GammaPhaseCorrection::shared(gamma, f);
    if (corr.active()) {
        std::vector<float> tmp(4 * n);
        bendCorrect(corr, u.data(), static_cast<int>(4 * n), tmp.data());
    }
    const RippleShape& shape = RippleShape::of(f);
    // Per sample: r, p and t (the phase about its mean), and the normal equations of the
    // nuisance part (1, t, t²), solved once for p and once for r.
    struct Row {
        float r, p, t;
    };
    std::vector<Row> rows(n);
    double m[5] = {0, 0, 0, 0, 0}, mp[3] = {0, 0, 0}, mr[3] = {0, 0, 0};  // Σtᵏ, Σp·tᵏ, Σr·tᵏ
    for (size_t i = 0; i < n; ++i) {
        const float um = u[4 * i], u0 = u[4 * i + 1], up = u[4 * i + 2], ref = u[4 * i + 3];
        const int b = std::min(RippleShape::kBins - 1, static_cast<int>((ref - std::floor(ref)) * RippleShape::kBins));
        Row& q = rows[i];
        q.r = u0 - 0.5f * (um + up);
        q.p = shape.t[b];
        q.t = static_cast<float>(ref - refMean);
        const double t1 = q.t, t2 = t1 * t1;
        m[0] += 1, m[1] += t1, m[2] += t2, m[3] += t2 * t1, m[4] += t2 * t2;
        mp[0] += q.p, mp[1] += q.p * t1, mp[2] += q.p * t2;
        mr[0] += q.r, mr[1] += q.r * t1, mr[2] += q.r * t2;
    }
    const cv::Matx33d A(m[0], m[1], m[2], m[1], m[2], m[3], m[2], m[3], m[4]);
    const cv::Vec3d bp(mp[0], mp[1], mp[2]), br(mr[0], mr[1], mr[2]);
    cv::Vec3d cp, cr;
    if (!cv::solve(A, bp, cp, cv::DECOMP_SVD) || !cv::solve(A, br, cr, cv::DECOMP_SVD)) {
        se = 1.0;
        return 0.0;
    }
    double pp = 0, pr = 0;
    for (Row& q : rows) {
        const double t1 = q.t, t2 = t1 * t1;
        q.p = static_cast<float>(q.p - (cp[0] + cp[1] * t1 + cp[2] * t2));
        q.r = static_cast<float>(q.r - (cr[0] + cr[1] * t1 + cr[2] * t2));
        pp += double(q.p) * q.p;
        pr += double(q.p) * q.r;
    }
    if (!(pp > 0)) {
        se = 1.0;
        return 0.0;
    }
    // Weighted by block: each block's samples count by the inverse of their residual variance
    // about the ordinary fit (floored at a quarter of the median block's), so that the blocks
    // whose second differences vary most (an object's changing curvature, its edges, dim and
    // noisy pixels) count least and the smooth surfaces most.
    const double k0 = pr / pp;
    std::vector<double> blockVar(blocks, 0.0), w(blocks, 0.0);
    std::vector<int> blockCount(blocks, 0);
    for (size_t i = 0; i < n; ++i) {
        const double e = rows[i].r - k0 * rows[i].p;
        blockVar[s[i].block] += e * e;
        ++blockCount[s[i].block];
    }
    std::vector<double> used;
    for (int b = 0; b < blocks; ++b)
        if (blockCount[b]) used.push_back(blockVar[b] /= blockCount[b]);
    std::nth_element(used.begin(), used.begin() + used.size() / 2, used.end());
    const double floorVar = 0.25 * used[used.size() / 2];
    for (int b = 0; b < blocks; ++b) w[b] = 1.0 / (blockVar[b] + floorVar);
    double wpp = 0, wpr = 0;
    for (size_t i = 0; i < n; ++i) {
        const double wi = w[s[i].block];
        wpp += wi * rows[i].p * rows[i].p;
        wpr += wi * rows[i].p * rows[i].r;
    }
    if (!(wpp > 0 && floorVar > 0)) {
        se = 1.0;
        return 0.0;
    }
    const double k = wpr / wpp;
    std::vector<double> blockSum(blocks, 0.0);
    for (size_t i = 0; i < n; ++i) blockSum[s[i].block] += w[s[i].block] * rows[i].p * (rows[i].r - k * rows[i].p);
    double var = 0;
    for (double v : blockSum) var += v * v;
    se = std::sqrt(var) / wpp;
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
void keepSmoothSamples(std::vector<RippleSample>& s, PhaseFormula f) {
    // r ≈ −½·b''·Δ² in cycles, with Δ = (up − um)/2 the step over d and b'' in cycles per
    // cycle² (2π times its value in radians): |r| ≤ (π/4)·max|b''(θ)|·(up − um)².
    const double c = CV_PI / 4 * RippleShape::of(f).peak3;
    auto median = [](std::vector<float>& v) {
        std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
        return static_cast<double>(v[v.size() / 2]);
    };
    // The medians from every 8th sample.
    std::vector<float> dev, across, span;
    for (size_t i = 0; i < s.size(); i += 8) {
        dev.push_back(std::fabs(s[i].u0 - 0.5f * (s[i].um + s[i].up)));
        across.push_back(std::fabs(s[i].ref - s[i].u0));
        span.push_back(std::fabs(s[i].up - s[i].um));
    }
    const double noise = 5 * 1.4826 * median(dev), step = 4 * median(across), wide = 2.5 * median(span);
    s.erase(std::remove_if(s.begin(), s.end(),
                           [&](const RippleSample& x) {
                               const double r = x.u0 - 0.5 * (x.um + x.up), du = x.up - x.um;
                               return !(std::fabs(r) <= c * du * du + noise && std::fabs(x.ref - x.u0) <= step &&
                                        std::fabs(du) <= wide);
                           }),
            s.end());
}

}  // namespace

// Below this the estimate is not trusted: textured real scenes of a linear projector (the
// calibration boards' rows) showed ripples of γ = 1.07–1.13 at five to six standard errors,
// though their cue and fine phases agree to 0.5 px in every harmonic a bend would have.
constexpr double kMinGamma = 1.3;

double rippleGamma(std::vector<RippleSample> s, PhaseFormula f) {
    if (s.size() < 1000) return 1.0;
    keepSmoothSamples(s, f);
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

// Samples along x (alongX) or y of every `lineStep`th line and 8th pixel: the coordinate in
// cycles at ±d and at the pixel, the neighbour across the line as reference; visited in row
// order for either axis. `spread`: the mean |u(+d) − u(−d)|, which says along which axis the
// phase runs.
// Without `out`, only counts them.
size_t onePeriodSample(const cv::Mat& coord, const cv::Mat& mask, double length, bool alongX, int lineStep,
                       double& spread, std::vector<RippleSample>* out) {
    const int w = coord.cols, h = coord.rows, d = kOnePeriodStep;
    const int blocksPerRow = w / kBlockSize + 1;
    if (out) out->reserve(static_cast<size_t>(w) * h / (8 * lineStep) + 1);
    size_t count = 0;
    // Offsets of the neighbours at ±d and of the reference, in pixels of the row-major maps.
    const long along = alongX ? 1 : w, across = alongX ? w : 1;
    const int x0 = alongX ? d : lineStep / 2, xStep = alongX ? 8 : lineStep, x1 = alongX ? w - d : w - 1;
    const int y0 = alongX ? lineStep / 2 : d, yStep = alongX ? lineStep : 8, y1 = alongX ? h - 1 : h - d;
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
            ++count;
            if (out) out->push_back(r);
        }
    spread = count ? sum / count : 0.0;
    return count;
}

}  // namespace

double correctOnePeriodGamma(cv::Mat& coord, const cv::Mat& mask, double length, PhaseFormula formula) {
    CV_Assert(coord.type() == CV_32F && mask.type() == CV_8U && coord.size() == mask.size());
    // The axis along which the phase runs, from a sparse look at both (every 128th line), then the
    // sample along it, with lines as dense as it takes for about 9000 samples (every 4th line at
    // most: a small object in view) and no denser.
    double spreadX = 0, spreadY = 0, spread = 0;
    const size_t nx = onePeriodSample(coord, mask, length, true, 128, spreadX, nullptr);
    const size_t ny = onePeriodSample(coord, mask, length, false, 128, spreadY, nullptr);
    const bool alongX = spreadX >= spreadY;
    const size_t sparse = alongX ? nx : ny;
    const int lineStep = std::max(4, std::min(64, static_cast<int>(128 * sparse / 9000)));
    std::vector<RippleSample> samples;
    onePeriodSample(coord, mask, length, alongX, lineStep, spread, &samples);
    const double gamma = rippleGamma(std::move(samples), formula);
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
