#include "core/codec/gray_code_inverse.h"

#include <cmath>

#include "core/codec/phase_kernels.h"

namespace sl {

int GrayCodeInverseEncoder::bitsFor(int length) {
    int b = 1;
    while ((1 << b) < length) ++b;
    return b;
}

cv::Mat GrayCodeInverseEncoder::axisPattern(int k, const CodecAxis& a) const {
    const int bits = bitsFor(a.length);
    const int plane = k / 2, bit = bits - 1 - plane;
    const bool inverse = k % 2 == 1;
    cv::Mat row(1, a.length, CV_8U);
    for (int c = 0; c < a.length; ++c) {
        const bool on = ((kernels::grayEncode(c) >> bit) & 1u) != 0;
        row.at<uchar>(0, c) = (on != inverse) ? 255 : 0;
    }
    return row;
}

namespace {
// Sub-pixel refinement along one line of pixels (stride between neighbours).
// code: integer column per pixel; ok: mask; diff(plane, i) gives pattern − inverse.
template <typename Diff>
void refineLine(int n, const uint16_t* code, const uchar* ok, const Diff& diff, int bits, float* out,
                std::vector<float>& edgePos, std::vector<float>& edgeVal) {
    // Edges between neighbours with codes differing by exactly one column.
    edgePos.clear();
    edgeVal.clear();
    for (int i = 0; i < n; ++i) out[i] = static_cast<float>(code[i]);
    int i = 0;
    while (i < n) {
        if (!ok[i]) { ++i; continue; }
        int j = i;  // valid run [i, j)
        while (j < n && ok[j]) ++j;
        edgePos.clear();
        edgeVal.clear();
        for (int x = i; x + 1 < j; ++x) {
            const int c0 = code[x], c1 = code[x + 1];
            if (c0 == c1) continue;
            if (std::abs(c0 - c1) != 1) {
                edgePos.push_back(-1e9f);  // break: not interpolated across
                edgeVal.push_back(0);
                continue;
            }
            const int lo = std::min(c0, c1);
            const uint32_t flip = kernels::grayEncode(lo) ^ kernels::grayEncode(lo + 1);
            int bit = 0;
            while ((flip >> bit) != 1u) ++bit;
            const int plane = bits - 1 - bit;
            const float d0 = diff(plane, x), d1 = diff(plane, x + 1);
            float t = 0.5f;
            if ((d0 > 0) != (d1 > 0) && d0 != d1) t = d0 / (d0 - d1);
            edgePos.push_back(x + t);
            edgeVal.push_back(lo + 0.5f);
        }
        // Linear interpolation between consecutive edges of a monotonic run.
        const int E = static_cast<int>(edgePos.size());
        for (int e = 0; e + 1 < E; ++e) {
            const float p0 = edgePos[e], p1 = edgePos[e + 1];
            if (p0 < -1e8f || p1 < -1e8f || p1 <= p0) continue;
            const float v0 = edgeVal[e], v1 = edgeVal[e + 1];
            if (std::abs(v1 - v0) != 1.0f) continue;
            const int xb = static_cast<int>(std::ceil(p0)), xe = static_cast<int>(std::floor(p1));
            for (int x = xb; x <= xe && x < j; ++x)
                if (x >= i) out[x] = v0 + (x - p0) * (v1 - v0) / (p1 - p0);
        }
        i = j;
    }
}
}  // namespace

AxisMaps GrayCodeInverseDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const int bits = GrayCodeInverseEncoder::bitsFor(a.length);
    const cv::Size size = frames[0].size();
    const int w = size.width, h = size.height;
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    cv::Mat codes(size, CV_16U);
    // Pass 1: bits, Gray decoding, contrast and mask (row-parallel, vectorised kernels).
    kernels::forRows(h, [&](int r0, int r1) {
        std::vector<uint8_t> high(w), weak(w);
        for (int y = r0; y < r1; ++y) {
            uint16_t* code = codes.ptr<uint16_t>(y);
            std::fill(code, code + w, uint16_t(0));
            std::fill(high.begin(), high.end(), uint8_t(0));
            std::fill(weak.begin(), weak.end(), uint8_t(0));
            for (int p = 0; p < bits; ++p)
                kernels::bitPlanePairRow(frames[2 * p].ptr<uchar>(y), frames[2 * p + 1].ptr<uchar>(y), w,
                                         kMinContrast, code, weak.data(), high.data());
            kernels::grayDecodeRow(code, w);
            uchar* m = out.mask.ptr<uchar>(y);
            uchar* sh = out.shading.ptr<uchar>(y);
            for (int x = 0; x < w; ++x) {
                sh[x] = high[x];
                m[x] = (weak[x] <= 1 && high[x] >= kMinContrast && code[x] < a.length) ? 255 : 0;
            }
        }
    });
    // Pass 2: sub-pixel edges along the axis' camera direction.
    if (!a.vertical) {
        kernels::forRows(h, [&](int r0, int r1) {
            std::vector<float> ep, ev;
            std::vector<const uchar*> P(bits), N(bits);
            for (int y = r0; y < r1; ++y) {
                for (int p = 0; p < bits; ++p)
                    P[p] = frames[2 * p].ptr<uchar>(y), N[p] = frames[2 * p + 1].ptr<uchar>(y);
                auto diff = [&](int plane, int x) { return float(P[plane][x]) - float(N[plane][x]); };
                refineLine(w, codes.ptr<uint16_t>(y), out.mask.ptr<uchar>(y), diff, bits,
                           out.coord.ptr<float>(y), ep, ev);
            }
        });
    } else {
        cv::parallel_for_(cv::Range(0, w), [&](const cv::Range& r) {
            std::vector<float> ep, ev, line(h);
            std::vector<uint16_t> c(h);
            std::vector<uchar> m(h);
            for (int x = r.start; x < r.end; ++x) {
                for (int y = 0; y < h; ++y) c[y] = codes.at<uint16_t>(y, x), m[y] = out.mask.at<uchar>(y, x);
                auto diff = [&](int plane, int y) {
                    return float(frames[2 * plane].at<uchar>(y, x)) - float(frames[2 * plane + 1].at<uchar>(y, x));
                };
                refineLine(h, c.data(), m.data(), diff, bits, line.data(), ep, ev);
                for (int y = 0; y < h; ++y) out.coord.at<float>(y, x) = line[y];
            }
        });
    }
    return out;
}

SL_REGISTER_CODEC("GrayCodeInverse", "Gray code, all bit planes with inverses, sub-pixel edges", 3,
                  false, GrayCodeInverseEncoder, GrayCodeInverseDecoder);

}  // namespace sl
