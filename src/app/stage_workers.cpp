#include "app/stage_workers.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "app/preview_images.h"
#include "core/error.h"
#include "core/io/point_cloud_io.h"
#include "core/util/log.h"

namespace sl::app {

namespace {
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
std::string fixed1(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f", v);
    return buf;
}
// Logs the first few errors of a stage, then stays quiet so a broken input at 10 Hz does not
// flood the log.
void logStageError(int& count, const std::string& stage, const std::string& what) {
    ++count;
    if (count <= 3)
        logError(stage + ": " + what);
    else if (count == 4)
        logError(stage + ": further errors suppressed");
}
}  // namespace

// ---------------------------------------------------------------------------------------
// Decoder

DecoderWorker::DecoderWorker(const std::string& codec, CodecDir dir,
                             const CalibrationData& calibration)
    : codec_(codec), rangeU_(calibration.screenResX), rangeV_(calibration.screenResY) {
    decoder_ = CodecRegistry::instance().createDecoder(
        codec, CodecParams{calibration.screenResX, calibration.screenResY, dir});
}

DecoderWorker::~DecoderWorker() = default;

int DecoderWorker::numPatterns() const {
    return decoder_->numPatterns();
}

void DecoderWorker::post(FramePtr frames) {
    if (inbox_.put(std::move(frames)))
        QMetaObject::invokeMethod(this, &DecoderWorker::drain, Qt::QueuedConnection);
}

void DecoderWorker::finishInput() {
    drain();
    emit inputFinished();
}

void DecoderWorker::drain() {
    std::optional<FramePtr> item = inbox_.take();
    if (!item || !*item) return;
    const FramePayload& in = **item;
    try {
        const auto t0 = Clock::now();
        auto out = std::make_shared<DecodedPayload>();
        out->maps = decoder_->decode(in.frames);
        out->sequence = in.sequence;
        out->times = in.times;
        out->times.decodeMs = msSince(t0);
        DecodedPtr shared = out;
        emit decoded(shared);

        if (onPreview) {
            auto preview = std::make_shared<DecodedPreview>();
            preview->up = coordinateImage(shared->maps.up, shared->maps.mask, rangeU_);
            preview->vp = coordinateImage(shared->maps.vp, shared->maps.mask, rangeV_);
            preview->shading = greyImage(shared->maps.shading);
            preview->sequence = shared->sequence;
            onPreview(preview);
        }
    } catch (const std::exception& e) {
        logStageError(errors_, "Decoder (" + codec_ + ")", e.what());
    }
}

// ---------------------------------------------------------------------------------------
// Triangulator

std::shared_ptr<const Triangulator> TriangulatorCache::get(const std::string& key,
                                                           const CalibrationData& c,
                                                           const TriangulatorOptions& options) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!triangulator_ || key != key_) {
        const auto t0 = Clock::now();
        triangulator_ = std::make_shared<const Triangulator>(c, options);
        key_ = key;
        logInfo("Triangulator: rays for " + std::to_string(c.frameWidth) + "x" +
                std::to_string(c.frameHeight) + " prepared in " + fixed1(msSince(t0)) + " ms");
    }
    return triangulator_;
}

TriangulatorWorker::TriangulatorWorker(std::shared_ptr<TriangulatorCache> cache,
                                       std::string calibrationKey,
                                       const CalibrationData& calibration,
                                       const TriangulatorOptions& options)
    : cache_(std::move(cache)),
      key_(std::move(calibrationKey) + (options.correctProjectorDistortion ? "#kp" : "")),
      calibration_(calibration),
      options_(options) {}

TriangulatorWorker::~TriangulatorWorker() = default;

void TriangulatorWorker::post(DecodedPtr maps) {
    if (inbox_.put(std::move(maps)))
        QMetaObject::invokeMethod(this, &TriangulatorWorker::drain, Qt::QueuedConnection);
}

void TriangulatorWorker::prepare() {
    try {
        if (!triangulator_) triangulator_ = cache_->get(key_, calibration_, options_);
    } catch (const std::exception& e) {
        logStageError(errors_, "Triangulator", e.what());
    }
}

void TriangulatorWorker::finishInput() {
    drain();
    emit inputFinished();
}

void TriangulatorWorker::drain() {
    std::optional<DecodedPtr> item = inbox_.take();
    if (!item || !*item) return;
    const DecodedPayload& in = **item;
    try {
        if (!triangulator_) triangulator_ = cache_->get(key_, calibration_, options_);
        const auto t0 = Clock::now();
        auto out = std::make_shared<CloudPayload>();
        triangulator_->triangulate(in.maps, out->cloud);
        out->sequence = in.sequence;
        out->times = in.times;
        out->times.triangulateMs = msSince(t0);
        out->display = makeDisplayCloud(out->cloud, displayLimit_.load());
        logInfo("Sequence " + std::to_string(out->sequence) + ": capture " +
                fixed1(out->times.captureMs) + " ms, decode " + fixed1(out->times.decodeMs) +
                " ms, triangulate " + fixed1(out->times.triangulateMs) + " ms, " +
                std::to_string(out->display->validPoints) + " points");
        if (!cloudFolder_.empty()) {
            char name[64];
            std::snprintf(name, sizeof name, "cloud_%06ld.ply", out->sequence);
            try {
                std::filesystem::create_directories(cloudFolder_);
                writePointCloud((std::filesystem::path(cloudFolder_) / name).string(), out->cloud);
            } catch (const std::exception& e) {
                logStageError(errors_, "Triangulator: writing cloud", e.what());
            }
        }
        emit cloudReady(CloudPtr(out));
    } catch (const std::exception& e) {
        logStageError(errors_, "Triangulator", e.what());
    }
}

std::shared_ptr<const DisplayCloud> makeDisplayCloud(const PointCloud& cloud, int maxPoints) {
    auto d = std::make_shared<DisplayCloud>();
    const cv::Mat& xyz = cloud.xyz;
    if (xyz.empty() || xyz.type() != CV_32FC3) return d;
    const bool haveShading = cloud.shading.size() == xyz.size() && cloud.shading.type() == CV_8UC1;

    int valid = 0;
    for (int y = 0; y < xyz.rows; ++y) {
        const cv::Vec3f* p = xyz.ptr<cv::Vec3f>(y);
        for (int x = 0; x < xyz.cols; ++x) valid += std::isfinite(p[x][2]) ? 1 : 0;
    }
    d->validPoints = valid;
    if (valid == 0) return d;
    int stride = 1;
    if (maxPoints > 0 && valid > maxPoints)
        stride = static_cast<int>(std::ceil(std::sqrt(double(valid) / maxPoints)));

    d->xyz.reserve(3 * (valid / (stride * stride) + 16));
    d->shading.reserve(valid / (stride * stride) + 16);
    float zMin = std::numeric_limits<float>::max(), zMax = std::numeric_limits<float>::lowest();
    for (int y = 0; y < xyz.rows; y += stride) {
        const cv::Vec3f* p = xyz.ptr<cv::Vec3f>(y);
        const unsigned char* g = haveShading ? cloud.shading.ptr<unsigned char>(y) : nullptr;
        for (int x = 0; x < xyz.cols; x += stride) {
            const cv::Vec3f& v = p[x];
            if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) continue;
            d->xyz.insert(d->xyz.end(), {v[0], v[1], v[2]});
            d->shading.push_back(g ? g[x] : 200);
            zMin = std::min(zMin, v[2]);
            zMax = std::max(zMax, v[2]);
        }
    }
    d->zMin = zMin;
    d->zMax = zMax;
    return d;
}

}  // namespace sl::app
