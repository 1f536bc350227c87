#include "app/scan_worker.h"

#include <QDateTime>
#include <chrono>
#include <filesystem>
#include <thread>

#include "app/preview_images.h"
#include "core/error.h"
#include "core/io/frame_sequence_io.h"
#include "core/util/log.h"
#include "devices/camera.h"
#include "devices/projector.h"

namespace sl::app {

namespace {
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
std::string sizeText(cv::Size s) {
    return std::to_string(s.width) + "x" + std::to_string(s.height);
}
}  // namespace

ScanWorker::ScanWorker(const AppSettings& settings, const CalibrationData& calibration)
    : settings_(settings), calibration_(calibration) {}

ScanWorker::~ScanWorker() = default;

bool ScanWorker::sleepUnlessStopped(int ms) {
    const auto end = Clock::now() + std::chrono::milliseconds(ms);
    while (Clock::now() < end) {
        if (stop_.load()) return false;
        std::this_thread::sleep_for(
            std::min<Clock::duration>(std::chrono::milliseconds(5), end - Clock::now()));
    }
    return !stop_.load();
}

void ScanWorker::run() {
    try {
        acquire();
    } catch (const std::exception& e) {
        const std::string msg = std::string("Scan: ") + e.what();
        logError(msg);
        emit failed(QString::fromStdString(msg));
    }
    emit finished();
}

void ScanWorker::acquire() {
    const AppSettings& s = settings_;
    std::unique_ptr<Camera> camera =
        CameraRegistry::instance().create(s.cameraBackend, s.cameraId, s.triggerMode);
    std::unique_ptr<Projector> projector =
        ProjectorRegistry::instance().create(s.projectorBackend, s.projectorId);
    camera->setTriggerMode(s.triggerMode);
    camera->setSettings(CameraSettings{s.shutterMs, s.gain});

    // The decoder and the triangulator work in the calibration's pattern space and frame
    // size; devices that disagree would give silently wrong clouds.
    if (projector->screenSize() != calibration_.screenSize())
        throw DeviceError(
            "projector " + projector->info().label + " has a " + sizeText(projector->screenSize()) +
            " screen but the calibration was made for " + sizeText(calibration_.screenSize()));
    if (camera->frameSize() != calibration_.frameSize())
        throw DeviceError(
            "camera " + camera->info().label() + " delivers " + sizeText(camera->frameSize()) +
            " frames but the calibration was made for " + sizeText(calibration_.frameSize()));

    const CodecParams params{calibration_.screenResX, calibration_.screenResY, s.direction};
    std::unique_ptr<Encoder> encoder = CodecRegistry::instance().createEncoder(s.codec, params);
    const int n = encoder->numPatterns();
    const bool needsUpload = projector->requiresPatternUpload();
    emit projectorOpened(needsUpload);
    if (!needsUpload) {
        std::vector<cv::Mat> patterns;
        patterns.reserve(n);
        for (int k = 0; k < n; ++k) patterns.push_back(encoder->fullPattern(k));
        projector->setPatterns(patterns);
    }

    logInfo("Scan: " + camera->info().label() + " with " + projector->info().label + ", codec " +
            s.codec + " (" + toString(s.direction) + ", " + std::to_string(n) + " patterns), " +
            (s.triggerMode == TriggerMode::Hardware ? "hardware" : "software") + " trigger, " +
            (s.continuous ? "continuous" : "single"));

    const auto timeout = std::chrono::milliseconds(
        1000 + static_cast<int>(s.shutterMs) + (s.triggerMode == TriggerMode::Hardware ? 1000 : 0));
    const std::string seqFolder = s.outputFolder.toStdString();
    const std::string runStamp =
        QDateTime::currentDateTime().toString("yyyyMMdd_HHmmss").toStdString();

    camera->startCapture();
    long sequence = 0;
    int failures = 0;
    while (!stop_.load()) {
        const auto t0 = Clock::now();
        FrameSequence frames(n);
        bool complete = true;
        for (int i = 0; i < n; ++i) {
            if (stop_.load()) {
                complete = false;
                break;
            }
            projector->displayPattern(i);
            if (s.triggerMode == TriggerMode::Software && s.triggerDelayMs > 0 &&
                !sleepUnlessStopped(s.triggerDelayMs)) {
                complete = false;
                break;
            }
            std::optional<CameraFrame> frame = camera->getFrame(timeout);
            if (!frame || frame->image.empty()) {
                logWarning("Scan: no frame from " + camera->info().label() + " for pattern " +
                           std::to_string(i) + " within " + std::to_string(timeout.count()) +
                           " ms");
                complete = false;
                break;
            }
            if (s.triggerMode == TriggerMode::Hardware) {
                if (frame->flags != 0 && i != 0) {
                    logInfo("Scan: synchronising sequence");
                    i = 0;
                }
                frames[(i + n - (s.triggerShift % n)) % n] = frame->image;
            } else {
                frames[i] = frame->image;
            }
        }
        if (stop_.load()) break;
        if (!complete) {
            if (++failures >= 3)
                throw DeviceError("camera " + camera->info().label() +
                                  " failed three sequences in a row");
            continue;
        }
        failures = 0;
        ++sequence;

        auto payload = std::make_shared<FramePayload>();
        payload->frames = std::move(frames);
        payload->sequence = sequence;
        payload->times.captureMs = msSince(t0);

        if (s.writeFrames) {
            const std::string dir = (std::filesystem::path(seqFolder) / ("frames_" + runStamp) /
                                     ("seq_" + std::to_string(sequence)))
                                        .string();
            try {
                writeFrameSequence(dir, payload->frames);
            } catch (const std::exception& e) {
                logError(std::string("Scan: writing frames: ") + e.what());
            }
        }
        FramePtr shared = payload;
        emit sequenceCaptured(shared);

        if (onPreview) {
            auto preview = std::make_shared<ScanPreview>();
            preview->frames = thumbnailGrid(shared->frames);
            preview->histogram = histogramImage(shared->frames, &preview->saturatedFraction);
            preview->sequence = sequence;
            onPreview(preview);
        }
        if (!s.continuous) break;
    }
    camera->stopCapture();
    projector->displayBlack();
    logInfo("Scan: stopped after " + std::to_string(sequence) + " sequences");
}

}  // namespace sl::app
