#include "core/codec/phase_shift_3_unwrap.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/codec/phase_chain.h"
#include "core/error.h"

namespace sl {

cv::Mat PhaseShift3UnwrapEncoder::axisPattern(int k, const CodecAxis& a) const {
    return phaseGroupPattern(k, 3, double(a.length) / kPeriods, a.length);
}

void PhaseShift3UnwrapDecoder::setReference(cv::Point pixel, double coordinate, bool vertical) {
    ref_[vertical ? 1 : 0] = Reference{pixel, coordinate};
}

namespace {
// Phases are handled in cycles (φ/2π) so wrapping is a plain rounding.
inline float wrapHalf(float d) { return d - kernels::roundNearest(d); }
}  // namespace

AxisMaps PhaseShift3UnwrapDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const double period = double(a.length) / PhaseShift3UnwrapEncoder::kPeriods;
    PhaseChainOptions o;
    o.shadingScale = 3.0f;
    o.minAmplitude = 25.0f / 3.0f;
    // Wrapped phase, shading and modulation mask from the shared kernel (one period = one
    // "absolute" group here; the coordinate is φ·p/2π).
    AxisMaps m = decodePhaseChain(frames, {{0, kernels::StepWeights::uniform(3), period}}, a, o);
    const int w = m.coord.cols, h = m.coord.rows, P = w * h;
    cv::Mat phase;
    m.coord.convertTo(phase, CV_32F, 1.0 / period);  // cycles in [0, 1)
    const float* ph = phase.ptr<float>();
    // The outermost pixel ring is dropped, so every valid pixel has four in-image neighbours
    // and the fill needs no bounds checks.
    m.mask.row(0).setTo(0);
    m.mask.row(h - 1).setTo(0);
    m.mask.col(0).setTo(0);
    m.mask.col(w - 1).setTo(0);
    const uchar* valid = m.mask.ptr<uchar>();

    // Quality: largest wrapped difference to a valid 4-neighbour (cycles, lower is better).
    cv::Mat quality(h, w, CV_32F, cv::Scalar(0.5));
    kernels::forRows(h, [&](int r0, int r1) {
        for (int y = r0; y < r1; ++y) {
            float* q = quality.ptr<float>(y);
            for (int x = 0; x < w; ++x) {
                const int i = y * w + x;
                if (!valid[i]) continue;
                float worst = -1;
                auto look = [&](int j) {
                    if (valid[j]) worst = std::max(worst, std::abs(wrapHalf(ph[i] - ph[j])));
                };
                if (x > 0) look(i - 1);
                if (x + 1 < w) look(i + 1);
                if (y > 0) look(i - w);
                if (y + 1 < h) look(i + w);
                q[x] = worst < 0 ? 0.5f : worst;
            }
        }
    });
    cv::Scalar mean, sd;
    cv::meanStdDev(quality, mean, sd, m.mask);
    const float levels[4] = {float(mean[0]), float(mean[0] + sd[0]), float(mean[0] + 2 * sd[0]), 0.5f};
    auto levelOf = [&](float q) { return q <= levels[0] ? 0 : q <= levels[1] ? 1 : q <= levels[2] ? 2 : 3; };

    // Seed: best smoothed quality among valid pixels.
    cv::Mat smooth;
    cv::blur(quality, smooth, cv::Size(15, 15));
    smooth.setTo(cv::Scalar(1e9), m.mask == 0);
    cv::Point seed;
    double best;
    cv::minMaxLoc(smooth, &best, nullptr, &seed);
    const auto& ref = ref_[a.vertical ? 1 : 0];
    // With a reference, the fill starts there, so its whole region is absolute.
    // A masked reference pixel is replaced by the nearest valid one within 5 px (the period
    // choice below tolerates the small coordinate change).
    cv::Point refSeed(-1, -1);
    if (ref) {
        int bestD = 1 << 30;
        for (int dy = -5; dy <= 5; ++dy)
            for (int dx = -5; dx <= 5; ++dx) {
                const cv::Point q = ref->pixel + cv::Point(dx, dy);
                if (!q.inside(cv::Rect(0, 0, w, h)) || !valid[q.y * w + q.x]) continue;
                if (dx * dx + dy * dy < bestD) bestD = dx * dx + dy * dy, refSeed = q;
            }
        if (refSeed.x >= 0) seed = refSeed, best = 0;
    }
    cv::Mat unwrapped(h, w, CV_32F, cv::Scalar(0));
    cv::Mat state(h, w, CV_8U, cv::Scalar(0));  // 0 new, 1 unwrapped, 2 deferred
    float* U = unwrapped.ptr<float>();
    uchar* st = state.ptr<uchar>();
    const float* qp = quality.ptr<float>();
    // A mixed pixel on a depth edge sits halfway between the two phases; π/4 per step keeps the
    // fill from crossing an edge in two half steps (smooth surfaces change far less per pixel).
    const float maxStep = 0.125f;  // π/4 in cycles
    if (best < 1e8) {
        std::vector<int> queue;
        queue.reserve(P);
        std::vector<std::pair<int, int>> deferred[4];
        const int s = seed.y * w + seed.x;
        U[s] = ph[s];
        st[s] = 1;
        queue.push_back(s);
        for (int level = 0; level < 4; ++level) {
            for (const auto& [j, from] : deferred[level]) {
                if (st[j] != 2) continue;
                U[j] = U[from] + wrapHalf(ph[j] - ph[from]);
                st[j] = 1;
                queue.push_back(j);
            }
            deferred[level].clear();
            for (size_t head = 0; head < queue.size(); ++head) {
                const int i = queue[head];
                auto visit = [&](int j) {
                    if (!valid[j] || st[j]) return;
                    const float d = wrapHalf(ph[j] - ph[i]);
                    if (std::abs(d) > maxStep) return;
                    const int l = levelOf(qp[j]);
                    if (l <= level) {
                        U[j] = U[i] + d;
                        st[j] = 1;
                        queue.push_back(j);
                    } else {
                        st[j] = 2;
                        deferred[l].emplace_back(j, i);
                    }
                };
                visit(i - 1);
                visit(i + 1);
                visit(i - w);
                visit(i + w);
            }
            queue.clear();
        }
    }
    // Period offset k: coordinate = (U/2π + k)·p.
    // hist[b]: pixels whose unwrapped cycle count floors to b; offset k puts b + k in [0, 4).
    long hist[128] = {0};
    for (int i = 0; i < P; ++i) {
        if (st[i] != 1) continue;
        const int b = static_cast<int>(std::floor(U[i])) + 64;
        if (b >= 0 && b < 128) ++hist[b];
    }
    long counts[64] = {0};
    const int kMin = -32;
    for (int c = 0; c < 64; ++c) {
        const int k = c + kMin;
        for (int b = -k; b < PhaseShift3UnwrapEncoder::kPeriods - k; ++b)
            if (b + 64 >= 0 && b + 64 < 128) counts[c] += hist[b + 64];
    }
    int bestK = 0;
    long bestCount = -1;
    for (int i = 0; i < 64; ++i)
        if (counts[i] > bestCount) bestCount = counts[i], bestK = i + kMin;
    if (ref) {
        const cv::Point p = refSeed;
        if (p.x < 0 || st[p.y * w + p.x] != 1)
            throw CodecError("PhaseShift3Unwrap: the reference pixel (" + std::to_string(ref->pixel.x) + ", " +
                             std::to_string(ref->pixel.y) + ") has no valid pixel within 5 px");
        const double f = U[p.y * w + p.x];
        bestK = static_cast<int>(std::lround(ref->coordinate / period - f));
    }
    for (int i = 0; i < P; ++i) {
        if (st[i] == 1) {
            m.coord.ptr<float>()[i] = static_cast<float>((U[i] + bestK) * period);
        } else {
            m.mask.ptr<uchar>()[i] = 0;
        }
    }
    return m;
}

SL_REGISTER_CODEC("PhaseShift3Unwrap", "3-step phase shift, 4 periods, spatial unwrapping", 3,
                  false, PhaseShift3UnwrapEncoder, PhaseShift3UnwrapDecoder);

}  // namespace sl
