// The scan stage: opens the camera and projector through their registries, shows each
// pattern, grabs one frame per pattern and hands every complete sequence on. Runs on its own
// QThread; a stop request takes effect at the next frame, so Stop returns within one
// sequence and a partial sequence is never passed on.
#pragma once

#include <QObject>
#include <atomic>
#include <functional>
#include <memory>

#include "app/app_settings.h"
#include "app/payloads.h"
#include "core/calibration/calibration_data.h"

namespace sl::app {

class ScanWorker : public QObject {
    Q_OBJECT
  public:
    ScanWorker(const AppSettings& settings, const CalibrationData& calibration);
    ~ScanWorker() override;

    // Thread-safe.
    void requestStop() { stop_.store(true); }
    bool stopRequested() const { return stop_.load(); }

    // Called on the scan thread for every sequence (thread-safe receivers only).
    std::function<void(ScanPreviewPtr)> onPreview;

  public slots:
    // The acquisition loop; returns when stopped, after one sequence in single mode, or on a
    // device error. Emits finished() last in every case.
    void run();

  signals:
    void sequenceCaptured(sl::app::FramePtr frames);
    void projectorOpened(bool requiresPatternUpload);
    void failed(QString message);
    void finished();

  private:
    void acquire();
    bool sleepUnlessStopped(int ms);

    AppSettings settings_;
    CalibrationData calibration_;
    std::atomic<bool> stop_{false};
};

}  // namespace sl::app
