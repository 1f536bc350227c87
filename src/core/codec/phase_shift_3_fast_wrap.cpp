#include "core/codec/phase_shift_3_fast_wrap.h"

#include <array>
#include <cmath>

#include "core/codec/phase_chain.h"

namespace sl {

cv::Mat PhaseShift3FastWrapEncoder::axisPattern(int k, const CodecAxis& a) const {
    return phaseGroupPattern(k, 3, a.length, a.length);
}

float PhaseShift3FastWrapDecoder::sectorPhase(float r) {
    return std::atan(1.7320508f * r / (2.0f - r));
}

namespace {
// The correction as a table over r in [0, 1] with linear interpolation (max error < 1e-6 rad).
struct SectorTable {
    static constexpr int kN = 1024;
    std::array<float, kN + 2> v{};
    SectorTable() {
        for (int i = 0; i <= kN + 1; ++i)
            v[i] = PhaseShift3FastWrapDecoder::sectorPhase(std::min(1.0f, float(i) / kN));
    }
    float operator()(float r) const {
        const float t = r * kN;
        const int i = static_cast<int>(t);
        return v[i] + (t - i) * (v[i + 1] - v[i]);
    }
};
}  // namespace

AxisMaps PhaseShift3FastWrapDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    static const SectorTable table;
    const cv::Size size = frames[0].size();
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const float third = 2.0943951f;  // π/3 · 2
    const float scale = a.length / 6.2831853f;
    kernels::forRows(size.height, [&](int r0, int r1) {
        for (int y = r0; y < r1; ++y) {
            const uchar *p0 = frames[0].ptr<uchar>(y), *p1 = frames[1].ptr<uchar>(y),
                        *p2 = frames[2].ptr<uchar>(y);
            float* u = out.coord.ptr<float>(y);
            uchar *m = out.mask.ptr<uchar>(y), *sh = out.shading.ptr<uchar>(y);
            for (int x = 0; x < size.width; ++x) {
                const int f0 = p0[x], f1 = p1[x], f2 = p2[x];
                int mx, md, mn;
                float base, sign;
                // Sectors of 60°; inside each, θ = base + sign·g(r). Ties go to the later
                // branch, which is continuous there (r = 0 or 1 at sector borders).
                if (f0 > f1 && f1 >= f2) { mx = f0; md = f1; mn = f2; base = 0; sign = 1; }
                else if (f1 >= f0 && f0 > f2) { mx = f1; md = f0; mn = f2; base = third; sign = -1; }
                else if (f1 > f2 && f2 >= f0) { mx = f1; md = f2; mn = f0; base = third; sign = 1; }
                else if (f2 >= f1 && f1 > f0) { mx = f2; md = f1; mn = f0; base = 2 * third; sign = -1; }
                else if (f2 > f0 && f0 >= f1) { mx = f2; md = f0; mn = f1; base = 2 * third; sign = 1; }
                else { mx = f0; md = f2; mn = f1; base = 3 * third; sign = -1; }
                const int range = mx - mn;
                const float r = range > 0 ? float(md - mn) / float(range) : 0.0f;
                float theta = base + sign * table(r);
                theta = theta >= 6.2831853f ? theta - 6.2831853f : theta;
                u[x] = theta * scale;
                sh[x] = static_cast<uchar>(mx);
                m[x] = (mx > 15 && mx < 255 && range > 10 && u[x] < a.length - 0.5f) ? 255 : 0;
            }
        }
    });
    return out;
}

SL_REGISTER_CODEC("PhaseShift3FastWrap", "3-step phase shift by sector intensity ratio, one period",
                  3, false, PhaseShift3FastWrapEncoder, PhaseShift3FastWrapDecoder);

}  // namespace sl
