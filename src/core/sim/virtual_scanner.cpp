#include "core/sim/virtual_scanner.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/io/point_cloud_io.h"  // writeFileAtomically

namespace fs = std::filesystem;

namespace sl::sim {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr int kAlbedoSamples = 8;  // per axis, for non-uniform albedo (box filter of the pixel)

// ---- deterministic noise -----------------------------------------------------------------

inline std::uint64_t splitmix64(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

// Standard normal quantiles at (i + 0.5) / 4096: a 12-bit uniform index gives a normal
// deviate with one lookup into an L1-resident table (tails truncated at ~3.5 sigma, which
// is immaterial once the signal is quantised to whole DN).
constexpr int kNormalBits = 12;
const float* normalTable() {
    static const std::vector<float> table = [] {
        const int n = 1 << kNormalBits;
        std::vector<float> t(n);
        for (int i = 0; i < n; ++i) {
            const double p = (i + 0.5) / n;
            double lo = -10, hi = 10;
            for (int it = 0; it < 60; ++it) {
                const double mid = 0.5 * (lo + hi);
                const double cdf = 0.5 * std::erfc(-mid / std::sqrt(2.0));
                (cdf < p ? lo : hi) = mid;
            }
            t[i] = static_cast<float>(0.5 * (lo + hi));
        }
        return t;
    }();
    return table.data();
}

inline std::uint8_t quantise(float v) {
    const int q = cvRound(v);
    return static_cast<std::uint8_t>(q < 0 ? 0 : (q > 255 ? 255 : q));
}

}  // namespace

// ---- tiling ------------------------------------------------------------------------------

cv::Mat tilePattern(const cv::Mat& pattern, cv::Size screen) {
    if (pattern.empty()) throw FrameError("virtual projector: empty pattern image");
    if (pattern.depth() != CV_8U)
        throw FrameError("virtual projector: pattern must be 8-bit, got depth " +
                         std::to_string(pattern.depth()));
    cv::Mat grey;
    if (pattern.channels() == 1) {
        grey = pattern;
    } else if (pattern.channels() == 3 || pattern.channels() == 4) {
        cv::extractChannel(pattern, grey, 0);
    } else {
        throw FrameError("virtual projector: pattern must have 1 or 3 channels");
    }
    if (grey.size() == screen) return grey.isContinuous() ? grey : grey.clone();
    cv::Mat tiled;
    cv::repeat(grey, screen.height / grey.rows + 1, screen.width / grey.cols + 1, tiled);
    return tiled(cv::Rect(0, 0, screen.width, screen.height)).clone();
}

// ---- ground truth ------------------------------------------------------------------------

int GroundTruth::countValid() const {
    return mask.empty() ? 0 : cv::countNonZero(mask);
}

void GroundTruth::save(const std::string& dir) const {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (!fs::is_directory(dir, ec)) throw SimError("ground truth: cannot create folder " + dir);
    auto write = [&](const std::string& name, const cv::Mat& m) {
        const std::string path = (fs::path(dir) / name).string();
        writeFileAtomically(path, [&](const std::string& tmp) {
            // Uncompressed: OpenCV stores 3-channel float TIFF as lossy LogLuv otherwise.
            bool ok = false;
            try {
                ok = fs::path(name).extension() == ".tiff"
                         ? cv::imwrite(tmp, m, {cv::IMWRITE_TIFF_COMPRESSION, 1})
                         : cv::imwrite(tmp, m);
            } catch (const cv::Exception&) {
            }
            if (!ok) throw SimError("ground truth: cannot write " + path);
        });
    };
    write("xyz.tiff", xyz);
    write("depth.tiff", depth);
    if (!up.empty()) write("up.tiff", up);
    if (!vp.empty()) write("vp.tiff", vp);
    write("mask.png", mask);
    write("shadow.png", shadow);
}

GroundTruth GroundTruth::load(const std::string& dir) {
    GroundTruth gt;
    auto read = [&](const std::string& name, int type, bool required) {
        const std::string p = (fs::path(dir) / name).string();
        std::error_code ec;
        if (!fs::is_regular_file(p, ec)) {
            if (required) throw SimError("ground truth: missing file " + p);
            return cv::Mat();
        }
        cv::Mat m = cv::imread(p, cv::IMREAD_UNCHANGED);
        if (m.empty()) throw SimError("ground truth: cannot read " + p);
        if (m.type() != type)
            throw SimError("ground truth: " + p + " has the wrong pixel type (" +
                           std::to_string(m.type()) + ", expected " + std::to_string(type) + ")");
        return m;
    };
    gt.xyz = read("xyz.tiff", CV_32FC3, true);
    gt.depth = read("depth.tiff", CV_32F, true);
    gt.up = read("up.tiff", CV_32F, false);
    gt.vp = read("vp.tiff", CV_32F, false);
    gt.mask = read("mask.png", CV_8U, true);
    gt.shadow = read("shadow.png", CV_8U, false);
    if (gt.xyz.size() != gt.depth.size() || gt.mask.size() != gt.depth.size() ||
        (!gt.up.empty() && gt.up.size() != gt.depth.size()) ||
        (!gt.vp.empty() && gt.vp.size() != gt.depth.size()))
        throw SimError("ground truth: files in " + dir + " have different sizes");
    return gt;
}

// ---- the scanner -------------------------------------------------------------------------

namespace {

struct RayTable {
    std::vector<cv::Vec3d> rays;
    std::vector<std::uint8_t> hasRay;
};

std::shared_ptr<const RayTable> cameraRays(const cv::Matx33d& K, const Distortion& k, int w,
                                           int h) {
    struct Entry {
        cv::Matx33d K;
        Distortion k;
        int w, h;
        std::shared_ptr<const RayTable> table;
    };
    static std::mutex mutex;
    static std::vector<Entry> cache;  // the two most recent cameras
    {
        std::lock_guard<std::mutex> lock(mutex);
        for (const Entry& e : cache)
            if (e.w == w && e.h == h && e.K == K && e.k == k) return e.table;
    }
    auto t = std::make_shared<RayTable>();
    const size_t n = static_cast<size_t>(w) * h;
    t->rays.resize(n);
    t->hasRay.assign(n, 0);
    cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& r) {
        for (int y = r.start; y < r.end; ++y)
            for (int x = 0; x < w; ++x) {
                cv::Vec3d d;
                if (pixelToRay(K, k, {double(x), double(y)}, d)) {
                    t->rays[size_t(y) * w + x] = d;
                    t->hasRay[size_t(y) * w + x] = 1;
                }
            }
    });
    std::lock_guard<std::mutex> lock(mutex);
    cache.insert(cache.begin(), Entry{K, k, w, h, t});
    if (cache.size() > 2) cache.pop_back();
    return t;
}

}  // namespace

struct VirtualScanner::Impl {
    VirtualRig rig;
    Scene scene;
    GroundTruth gt;

    // Per-pixel sampling and shading terms (row-major, camera size).
    std::vector<std::int32_t> index;   // offset of the top-left bilinear tap, -1 = unlit
    std::vector<float> fx, fy;         // bilinear weights
    std::vector<float> albedo;         // effective (pixel-averaged) albedo, 0 where no surface
    std::vector<float> incidence;      // cos(incidence) * distance falloff (geometry only)
    std::vector<float> projectorDist;  // distance to the projector centre, mm
    // Derived from the radiometry (setRadiometry):
    std::vector<float> litGain;      // albedo * brightness * cos * falloff
    std::vector<float> ambientTerm;  // albedo * ambient
    std::array<float, 256> response{};

    void precompute();
    void applyRadiometry();
    void renderInto(const cv::Mat& pattern, std::uint64_t frameIndex, const CameraRadiometry& cam,
                    cv::Mat& out) const;
};

void VirtualScanner::Impl::precompute() {
    const CalibrationData& c = rig.calibration;
    const int w = c.frameWidth, h = c.frameHeight;
    const int W = c.screenResX, H = c.screenResY;
    const size_t n = static_cast<size_t>(w) * h;

    // Rays on the raw (distorted) grid, one per pixel centre (shared between scanners of
    // the same camera: calibration sets render many scenes with one rig).
    const std::shared_ptr<const RayTable> table = cameraRays(c.Kc, c.kc, w, h);
    const std::vector<cv::Vec3d>& rays = table->rays;
    const std::vector<std::uint8_t>& hasRay = table->hasRay;

    gt.xyz.create(h, w, CV_32FC3);
    gt.depth.create(h, w, CV_32F);
    gt.up.create(h, w, CV_32F);
    gt.vp.create(h, w, CV_32F);
    gt.mask.create(h, w, CV_8U);
    gt.shadow.create(h, w, CV_8U);
    gt.surface.create(h, w, CV_32S);
    index.assign(n, -1);
    fx.assign(n, 0.f);
    fy.assign(n, 0.f);
    albedo.assign(n, 0.f);
    incidence.assign(n, 0.f);
    projectorDist.assign(n, 0.f);

    const cv::Vec3d C = rig.projectorCentre();
    const cv::Matx33d Rp = c.Rp;
    const cv::Vec3d Tp = c.Tp;

    cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& r) {
        for (int y = r.start; y < r.end; ++y) {
            cv::Vec3f* xyz = gt.xyz.ptr<cv::Vec3f>(y);
            float* depth = gt.depth.ptr<float>(y);
            float* up = gt.up.ptr<float>(y);
            float* vp = gt.vp.ptr<float>(y);
            std::uint8_t* mask = gt.mask.ptr<std::uint8_t>(y);
            std::uint8_t* shadow = gt.shadow.ptr<std::uint8_t>(y);
            std::int32_t* surf = gt.surface.ptr<std::int32_t>(y);
            for (int x = 0; x < w; ++x) {
                const size_t i = size_t(y) * w + x;
                xyz[x] = cv::Vec3f(kNaN, kNaN, kNaN);
                depth[x] = up[x] = vp[x] = kNaN;
                mask[x] = shadow[x] = 0;
                surf[x] = -1;
                if (!hasRay[i]) continue;
                const cv::Vec3d d = rays[i];
                Hit hit;
                if (!scene.intersect({0, 0, 0}, d, 1e-6, 1e9, hit)) continue;
                const cv::Vec3d X = hit.point;
                xyz[x] = cv::Vec3f(float(X[0]), float(X[1]), float(X[2]));
                depth[x] = float(X[2]);
                surf[x] = hit.surface;

                // Albedo: box filter over the pixel for procedural / texture albedos. Sub-pixel
                // rays come from bilinear interpolation of the neighbouring pixel rays (the ray
                // field is smooth; the error is second order). Pixels whose footprint corners
                // agree with the centre are taken as uniform; the others get 8x8 samples.
                const Surface& s = scene.surfaces[hit.surface];
                double a = s.albedo.at(hit.u, hit.v);
                if (!s.albedo.isUniform()) {
                    auto subRay = [&](double ox, double oy, cv::Vec3d& out) {
                        const int xn = std::clamp(ox < 0 ? x - 1 : x + 1, 0, w - 1);
                        const int yn = std::clamp(oy < 0 ? y - 1 : y + 1, 0, h - 1);
                        if (!hasRay[size_t(y) * w + xn] || !hasRay[size_t(yn) * w + x] ||
                            !hasRay[size_t(yn) * w + xn])
                            return false;
                        const double ax = std::abs(ox), ay = std::abs(oy);
                        out = cv::normalize((1 - ax) * (1 - ay) * d +
                                            ax * (1 - ay) * rays[size_t(y) * w + xn] +
                                            (1 - ax) * ay * rays[size_t(yn) * w + x] +
                                            ax * ay * rays[size_t(yn) * w + xn]);
                        return true;
                    };
                    auto sample = [&](double ox, double oy, double& value) {
                        cv::Vec3d ds;
                        Hit hs;
                        if (!subRay(ox, oy, ds) ||
                            !scene.intersectSurface(hit.surface, {0, 0, 0}, ds, 1e-6, 1e9, hs))
                            return false;
                        value = s.albedo.at(hs.u, hs.v);
                        return true;
                    };
                    bool uniform = true;
                    for (int corner = 0; corner < 4 && uniform; ++corner) {
                        double v;
                        if (!sample(corner & 1 ? 0.5 : -0.5, corner & 2 ? 0.5 : -0.5, v) || v != a)
                            uniform = false;
                    }
                    if (!uniform) {
                        double sum = 0;
                        int cnt = 0;
                        for (int sy = 0; sy < kAlbedoSamples; ++sy)
                            for (int sx = 0; sx < kAlbedoSamples; ++sx) {
                                double v;
                                if (sample((sx + 0.5) / kAlbedoSamples - 0.5,
                                           (sy + 0.5) / kAlbedoSamples - 0.5, v)) {
                                    sum += v;
                                    ++cnt;
                                }
                            }
                        if (cnt > 0) a = sum / cnt;
                    }
                }
                albedo[i] = float(a);

                // Lighting: the surface is two-sided; orient the normal toward the camera.
                cv::Vec3d nrm = hit.normal;
                if (nrm.dot(d) > 0) nrm = -nrm;
                cv::Vec3d l = C - X;
                const double dist = cv::norm(l);
                l /= dist;
                const double cosI = nrm.dot(l);
                bool lit = cosI > 0;
                if (lit) {
                    const double eps = 1e-6 * std::max(1.0, cv::norm(X));
                    lit = !scene.occluded(X, l, eps, dist - eps);
                }
                cv::Point2d q;
                if (lit) lit = projectPoint(c.Kp, c.kp, Rp * X + Tp, q);
                if (lit) lit = q.x >= -0.5 && q.x <= W - 0.5 && q.y >= -0.5 && q.y <= H - 0.5;
                if (!lit) {
                    shadow[x] = 255;
                    continue;
                }
                mask[x] = 255;
                up[x] = float(q.x);
                vp[x] = float(q.y);
                incidence[i] = float(cosI);
                projectorDist[i] = float(dist);
                // Bilinear taps: pattern pixel centres at integers, edge pixels extend by 1/2.
                const double u = std::clamp(q.x, 0.0, double(W - 1));
                const double v = std::clamp(q.y, 0.0, double(H - 1));
                const int x0 = std::min(int(u), W - 2), y0 = std::min(int(v), H - 2);
                index[i] = y0 * W + x0;
                fx[i] = float(u - x0);
                fy[i] = float(v - y0);
            }
        }
    });
}

void VirtualScanner::Impl::applyRadiometry() {
    const RigRadiometry& r = rig.radiometry;
    const size_t n = albedo.size();
    litGain.resize(n);
    ambientTerm.resize(n);
    const double d0 = r.projector.falloffReferenceMm;
    for (size_t i = 0; i < n; ++i) {
        double g = 0;
        if (index[i] >= 0) {
            g = albedo[i] * r.projector.brightness * incidence[i];
            if (d0 > 0) g *= (d0 / projectorDist[i]) * (d0 / projectorDist[i]);
        }
        litGain[i] = float(g);
        ambientTerm[i] = float(albedo[i] * r.ambient);
    }
    const double b = r.projector.blackLevel, gamma = r.projector.gamma;
    for (int p = 0; p < 256; ++p) response[p] = float(b + (1.0 - b) * std::pow(p / 255.0, gamma));
}

void VirtualScanner::Impl::renderInto(const cv::Mat& patternIn, std::uint64_t frameIndex,
                                      const CameraRadiometry& cam, cv::Mat& out) const {
    const CalibrationData& c = rig.calibration;
    const int w = c.frameWidth, h = c.frameHeight;
    const int W = c.screenResX;
    const cv::Mat pattern = tilePattern(patternIn, c.screenSize());
    out.create(h, w, CV_8U);

    const float scale = float(cam.responsivity * cam.exposureMs);  // DN at 0 dB per unit
    const float gain = float(cam.gainLinear());
    const float black = float(cam.blackLevelDn);
    const bool noise = rig.radiometry.noise;
    const float shotVar = float(double(gain) * gain / cam.electronsPerDn);
    const float readVar = float(cam.readNoiseDn * cam.readNoiseDn);
    const std::uint64_t seed =
        splitmix64(rig.radiometry.seed * 0x2545F4914F6CDD1Dull ^ splitmix64(frameIndex));
    const float* gauss = normalTable();
    const std::uint8_t* pat = pattern.ptr<std::uint8_t>(0);
    const float* lut = response.data();

    // Optical image (pattern sample * shading), before gain and noise.
    auto signalRow = [&](int y, float* S) {
        const size_t base = size_t(y) * w;
        const std::int32_t* idx = index.data() + base;
        const float* wx = fx.data() + base;
        const float* wy = fy.data() + base;
        const float* lg = litGain.data() + base;
        const float* am = ambientTerm.data() + base;
        for (int x = 0; x < w; ++x) {
            float L = 0.f;
            const std::int32_t k = idx[x];
            if (k >= 0) {
                const std::uint8_t* p = pat + k;
                const float a = wx[x], b = wy[x];
                const float top = lut[p[0]] + a * (lut[p[1]] - lut[p[0]]);
                const float bot = lut[p[W]] + a * (lut[p[W + 1]] - lut[p[W]]);
                L = top + b * (bot - top);
            }
            S[x] = scale * (am[x] + lg[x] * L);
        }
    };
    // Gain, noise, black level, 8-bit quantisation with saturation.
    auto sensorRow = [&](int y, const float* S, std::uint8_t* o) {
        if (!noise) {
            for (int x = 0; x < w; ++x) o[x] = quantise(gain * S[x] + black);
            return;
        }
        // Five 12-bit uniforms per 64-bit draw.
        constexpr std::uint64_t kMask = (1u << kNormalBits) - 1;
        std::uint64_t state = splitmix64(seed ^ (std::uint64_t(y) * 0xD1B54A32D192ED03ull));
        for (int x0 = 0; x0 < w; x0 += 5) {
            state = splitmix64(state);
            const int xe = std::min(x0 + 5, w);
            std::uint64_t bits = state;
            for (int x = x0; x < xe; ++x, bits >>= kNormalBits) {
                const float sigma = std::sqrt(shotVar * std::max(S[x], 0.f) + readVar);
                o[x] = quantise(gain * S[x] + black + sigma * gauss[bits & kMask]);
            }
        }
    };

    if (cam.defocusSigmaPx > 0) {
        cv::Mat S(h, w, CV_32F);
        cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& r) {
            for (int y = r.start; y < r.end; ++y) signalRow(y, S.ptr<float>(y));
        });
        cv::GaussianBlur(S, S, cv::Size(0, 0), cam.defocusSigmaPx, cam.defocusSigmaPx,
                         cv::BORDER_REFLECT);
        cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& r) {
            for (int y = r.start; y < r.end; ++y)
                sensorRow(y, S.ptr<float>(y), out.ptr<std::uint8_t>(y));
        });
        return;
    }
    cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& r) {
        std::vector<float> S(w);
        for (int y = r.start; y < r.end; ++y) {
            signalRow(y, S.data());
            sensorRow(y, S.data(), out.ptr<std::uint8_t>(y));
        }
    });
}

VirtualScanner::VirtualScanner(VirtualRig rig, Scene scene) : impl_(std::make_unique<Impl>()) {
    rig.validate("virtual rig");
    impl_->rig = std::move(rig);
    impl_->scene = std::move(scene);
    impl_->precompute();
    impl_->applyRadiometry();
}

VirtualScanner::~VirtualScanner() = default;
VirtualScanner::VirtualScanner(VirtualScanner&&) noexcept = default;
VirtualScanner& VirtualScanner::operator=(VirtualScanner&&) noexcept = default;

VirtualScanner VirtualScanner::load(const std::string& rigPath, const std::string& scenePath) {
    VirtualRig rig = rigPath.empty() ? VirtualRig::loadDefault() : VirtualRig::load(rigPath);
    Scene scene = scenePath.empty() ? Scene::loadDefault() : Scene::load(scenePath);
    return VirtualScanner(std::move(rig), std::move(scene));
}

VirtualScanner VirtualScanner::loadDefault() {
    return load("", "");
}

const VirtualRig& VirtualScanner::rig() const {
    return impl_->rig;
}
const Scene& VirtualScanner::scene() const {
    return impl_->scene;
}
const GroundTruth& VirtualScanner::groundTruth() const {
    return impl_->gt;
}

void VirtualScanner::setRadiometry(const RigRadiometry& radiometry) {
    impl_->rig.radiometry = radiometry;
    impl_->applyRadiometry();
}

void VirtualScanner::setNoise(bool on) {
    impl_->rig.radiometry.noise = on;
}
void VirtualScanner::setSeed(std::uint64_t seed) {
    impl_->rig.radiometry.seed = seed;
}

cv::Mat VirtualScanner::render(const cv::Mat& pattern, std::uint64_t frameIndex) const {
    return render(pattern, frameIndex, impl_->rig.radiometry.camera);
}

cv::Mat VirtualScanner::render(const cv::Mat& pattern, std::uint64_t frameIndex,
                               const CameraRadiometry& camera) const {
    cv::Mat out;
    impl_->renderInto(pattern, frameIndex, camera, out);
    return out;
}

void VirtualScanner::render(const cv::Mat& pattern, std::uint64_t frameIndex,
                            const CameraRadiometry& camera, cv::Mat& out) const {
    impl_->renderInto(pattern, frameIndex, camera, out);
}

cv::Mat VirtualScanner::renderFlat(int level, std::uint64_t frameIndex) const {
    const cv::Mat flat(1, 1, CV_8U, cv::Scalar(std::clamp(level, 0, 255)));
    return render(flat, frameIndex);
}

FrameSequence VirtualScanner::renderSequence(const Encoder& encoder,
                                             std::uint64_t firstFrameIndex) const {
    FrameSequence frames;
    const int n = encoder.numPatterns();
    frames.reserve(n);
    for (int k = 0; k < n; ++k) frames.push_back(render(encoder.pattern(k), firstFrameIndex + k));
    return frames;
}

FrameSequence VirtualScanner::renderSequence(const std::string& codec, CodecDir dir,
                                             std::uint64_t firstFrameIndex) const {
    CodecParams p;
    p.screenCols = impl_->rig.calibration.screenResX;
    p.screenRows = impl_->rig.calibration.screenResY;
    p.dir = dir;
    const auto encoder = CodecRegistry::instance().createEncoder(codec, p);
    return renderSequence(*encoder, firstFrameIndex);
}

bool VirtualScanner::cameraPixel(const cv::Vec3d& X, cv::Point2d& pixel) const {
    const CalibrationData& c = impl_->rig.calibration;
    return projectPoint(c.Kc, c.kc, X, pixel);
}

bool VirtualScanner::projectorPixel(const cv::Vec3d& X, cv::Point2d& pixel) const {
    const CalibrationData& c = impl_->rig.calibration;
    return projectPoint(c.Kp, c.kp, c.Rp * X + c.Tp, pixel);
}

}  // namespace sl::sim
