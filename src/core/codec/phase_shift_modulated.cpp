#include "core/codec/phase_shift_modulated.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/codec/axis_codec.h"
#include "core/codec/phase_chain.h"
#include "core/error.h"

namespace sl {

namespace {
constexpr int kPeriodsX = 24, kPeriodsY = 16;
int countFor(const CodecParams& p) {
    codecAxes(p);  // validates
    return 9 + (hasHorizontal(p.dir) ? 3 : 0) + (hasVertical(p.dir) ? 3 : 0);
}

// Projector response self-calibration. The carrier demodulation D_j = |F1| removes the ambient
// term, so D_j is proportional to the column carrier seen through the projector response R:
// D_j ∝ R(½ + ½cos(θ − 2πj/3)). For a linear projector its 3-step modulation depth
// (amplitude / mean) is exactly 1 at every pixel, whatever the scene; a power-law response
// R(v) = v^γ raises it (mean depth 1.38 at γ = 2.2). The mean depth over the image therefore
// measures γ, and the 3-step phase error of a full-contrast sinusoid seen through v^γ (up to
// ±0.28 rad at γ = 2.2, i.e. ±4.5 % of the axis on the one-period cue) is then a known function
// of the phase that is inverted for the cue and the fine phase alike.
// Carrier removal for one axis: D_j = |F1| over the three frames that share carrier j.
inline void carrierFree(const uchar* const* I, int axis, int n, float* const* D) {
    for (int j = 0; j < 3; ++j) {
        const uchar *a, *b, *c;
        if (axis == 0) a = I[3 * j], b = I[3 * j + 1], c = I[3 * j + 2];
        else a = I[j], b = I[3 + j], c = I[6 + j];
        float* d = D[j];
        for (int i = 0; i < n; ++i) {
            const float re = a[i] - 0.5f * (float(b[i]) + float(c[i]));
            const float im = 0.8660254f * (float(b[i]) - float(c[i]));
            d[i] = std::sqrt(re * re + im * im);
        }
    }
}

// Mean 3-step modulation depth of D over well-lit, unclipped pixels of every 4th row.
double estimateGamma(const FrameSequence& frames, int axis) {
    const int n = frames[0].cols;
    std::vector<float> buf(3 * n);
    float* D[3] = {buf.data(), buf.data() + n, buf.data() + 2 * n};
    double sum = 0;
    long count = 0;
    for (int y = 0; y < frames[0].rows; y += 4) {
        const uchar* I[9];
        for (int k = 0; k < 9; ++k) I[k] = frames[k].ptr<uchar>(y);
        carrierFree(I, axis, n, D);
        for (int i = 0; i < n; ++i) {
            uchar mx = 0;
            for (int k = 0; k < 9; ++k) mx = std::max(mx, I[k][i]);
            const float re = D[0][i] - 0.5f * (D[1][i] + D[2][i]);
            const float im = 0.8660254f * (D[1][i] - D[2][i]);
            const float mean = (D[0][i] + D[1][i] + D[2][i]) / 3.0f;
            const float amp = (2.0f / 3.0f) * std::sqrt(re * re + im * im);
            if (mx == 255 || amp < 20.0f || mean <= 0) continue;
            sum += amp / mean;
            ++count;
        }
    }
    return count > 100 ? kernels::gammaFromThreeStepDepth(sum / count) : 1.0;
}
}  // namespace

PhaseShiftModulatedEncoder::PhaseShiftModulatedEncoder(const CodecParams& p) : Encoder(p) {
    countFor(p);
}
int PhaseShiftModulatedEncoder::numPatterns() const { return countFor(params_); }

cv::Mat PhaseShiftModulatedEncoder::pattern(int k) const {
    const int W = params_.screenCols, H = params_.screenRows;
    if (k < 0 || k >= numPatterns()) throw CodecError("PhaseShiftModulated: pattern index out of range");
    if (k < 9) {
        const int x = k / 3, y = k % 3;
        std::vector<double> L(W), M(H);
        for (int c = 0; c < W; ++c)
            L[c] = 0.5 + 0.5 * std::cos(2 * CV_PI * c / (double(W) / kPeriodsX) - 2 * CV_PI * x / 3);
        for (int r = 0; r < H; ++r)
            M[r] = 0.5 + 0.5 * std::cos(2 * CV_PI * r / (double(H) / kPeriodsY) - 2 * CV_PI * y / 3);
        cv::Mat p(H, W, CV_8U);
        for (int r = 0; r < H; ++r) {
            uchar* row = p.ptr<uchar>(r);
            for (int c = 0; c < W; ++c) row[c] = cv::saturate_cast<uchar>(255.0 * L[c] * M[r]);
        }
        return p;
    }
    k -= 9;
    const bool vertical = !hasHorizontal(params_.dir) || k >= 3;
    const int step = k % 3;
    const int len = vertical ? H : W;
    cv::Mat row = phaseGroupPattern(step, 3, len, len);
    if (!vertical) return row;
    cv::Mat col;
    cv::transpose(row, col);
    return col;
}

PhaseShiftModulatedDecoder::PhaseShiftModulatedDecoder(const CodecParams& p) : Decoder(p) {
    countFor(p);
}
int PhaseShiftModulatedDecoder::numPatterns() const { return countFor(params_); }

DecodedMaps PhaseShiftModulatedDecoder::decode(const FrameSequence& frames) const {
    checkFrames(frames);
    const cv::Size size = frames[0].size();
    const int n = size.width;
    DecodedMaps out;
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const bool doH = hasHorizontal(params_.dir), doV = hasVertical(params_.dir);
    if (doH) out.up.create(size, CV_32F);
    if (doV) out.vp.create(size, CV_32F);
    const kernels::StepWeights w3 = kernels::StepWeights::uniform(3);
    const double gamma = estimateGamma(frames, doH ? 0 : 1);
    const kernels::GammaPhaseCorrection corr(gamma);
    kernels::forRows(size.height, [&](int r0, int r1) {
        kernels::RowScratch s(8, n);
        float *S = s.row(0), *C = s.row(1), *phase = s.row(2), *amp = s.row(3), *coarse = s.row(4);
        float* D[3] = {s.row(5), s.row(6), s.row(7)};
        std::vector<uchar> mx(n), mxc(n);
        for (int y = r0; y < r1; ++y) {
            uchar* mask = out.mask.ptr<uchar>(y);
            std::fill(mask, mask + n, uchar(255));
            const uchar* I[9];
            for (int k = 0; k < 9; ++k) I[k] = frames[k].ptr<uchar>(y);
            for (int i = 0; i < n; ++i) {
                uchar m = 0;
                for (int k = 0; k < 9; ++k) m = std::max(m, I[k][i]);
                mx[i] = m;
            }
            int cueFrame = 9;
            bool first = true;
            for (int axis = 0; axis < 2; ++axis) {
                if ((axis == 0 && !doH) || (axis == 1 && !doV)) continue;
                carrierFree(I, axis, n, D);
                for (int i = 0; i < n; ++i) {
                    S[i] = w3.s[0] * D[0][i] + w3.s[1] * D[1][i] + w3.s[2] * D[2][i];
                    C[i] = w3.c[0] * D[0][i] + w3.c[1] * D[1][i] + w3.c[2] * D[2][i];
                }
                kernels::phaseRow(S, C, 1.0f, n, phase, amp);
                corr.apply(phase, n);
                const int L = axis == 0 ? params_.screenCols : params_.screenRows;
                const int periods = axis == 0 ? kPeriodsX : kPeriodsY;
                const uchar* cue[3] = {frames[cueFrame].ptr<uchar>(y), frames[cueFrame + 1].ptr<uchar>(y),
                                       frames[cueFrame + 2].ptr<uchar>(y)};
                cueFrame += 3;
                float* cphase = s.row(0);  // S is free again
                kernels::accumulateRow(cue, w3, n, cphase, C, nullptr, mxc.data());
                kernels::phaseRow(cphase, C, 1.0f, n, cphase, nullptr);
                corr.apply(cphase, n);
                const float scale = L / kernels::kTwoPi;
                for (int i = 0; i < n; ++i) coarse[i] = cphase[i] * scale;
                float* coord = axis == 0 ? out.up.ptr<float>(y) : out.vp.ptr<float>(y);
                kernels::unwrapRow(phase, coarse, float(double(L) / periods), periods - 1, n, coord, mask);
                kernels::maskEdgeRow(coord, float(L), n, mask);
                // The carrier-free sinusoid has amplitude B_D = 3/4 of the frames' modulation
                // times ½ (the other carrier's mean); the original's shading = sat8(|F1|·2/3) = B_D.
                kernels::thresholdMaskRow(amp, 20.0f, n, mask);
                kernels::saturationMaskRow(mxc.data(), n, mask);
                if (first) kernels::toShadingRow(amp, 1.0f, n, out.shading.ptr<uchar>(y));
                first = false;
            }
            kernels::saturationMaskRow(mx.data(), n, mask);
        }
    });
    return out;
}

SL_REGISTER_CODEC("PhaseShiftModulated", "3x3 carrier-modulated phase shift, 24 periods, with a cue", 3,
                  false, PhaseShiftModulatedEncoder, PhaseShiftModulatedDecoder);

}  // namespace sl
