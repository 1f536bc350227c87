#include "core/codec/phase_shift_modulated.h"

#include <cmath>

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
                // Carrier removal: D_j = |F1| over the three frames that share carrier j.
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
                for (int i = 0; i < n; ++i) {
                    S[i] = w3.s[0] * D[0][i] + w3.s[1] * D[1][i] + w3.s[2] * D[2][i];
                    C[i] = w3.c[0] * D[0][i] + w3.c[1] * D[1][i] + w3.c[2] * D[2][i];
                }
                kernels::phaseRow(S, C, 1.0f, n, phase, amp);
                const int L = axis == 0 ? params_.screenCols : params_.screenRows;
                const int periods = axis == 0 ? kPeriodsX : kPeriodsY;
                const uchar* cue[3] = {frames[cueFrame].ptr<uchar>(y), frames[cueFrame + 1].ptr<uchar>(y),
                                       frames[cueFrame + 2].ptr<uchar>(y)};
                cueFrame += 3;
                float* cphase = s.row(0);  // S is free again
                kernels::accumulateRow(cue, w3, n, cphase, C, nullptr, mxc.data());
                kernels::phaseRow(cphase, C, 1.0f, n, cphase, nullptr);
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
