// The scan pipeline: scan, decode and triangulation workers on three QThreads, wired by
// signals that carry std::shared_ptr<const ...> payloads into one-slot mailboxes. The GUI
// side has mailboxes too (cloud, scan preview, decoded preview): it is woken by a queued
// signal and takes the newest item, so slow rendering never blocks or backs up the workers.
//
// Lifecycle: start() creates the threads; stop() asks the scan loop to stop (it does so at
// the next frame), then joins all three threads before returning. In single-shot mode, and
// for reconstruct(), the pipeline drains itself: once the last sequence has reached the
// triangulator the threads are joined and stopped() is emitted.
#pragma once

#include <QObject>
#include <QPointer>
#include <QThread>
#include <atomic>
#include <memory>
#include <mutex>
#include <vector>

#include "app/app_settings.h"
#include "app/mailbox.h"
#include "app/payloads.h"
#include "core/calibration/calibration_data.h"

namespace sl::app {

class ScanWorker;
class DecoderWorker;
class TriangulatorWorker;
class TriangulatorCache;

class Pipeline : public QObject {
    Q_OBJECT
  public:
    enum class State { Idle, Scanning, Draining };

    explicit Pipeline(QObject* parent = nullptr);
    ~Pipeline() override;

    // Starts scanning with `settings` (continuous or single). On failure returns false and
    // sets `error` (codec, calibration or setup problem); device errors arrive via failed().
    bool start(const AppSettings& settings, QString* error = nullptr);
    // Decodes and triangulates one already captured sequence with the current settings.
    // `calibrationPath` overrides the settings' calibration when not empty.
    bool reconstruct(FrameSequence frames, const AppSettings& settings,
                     const QString& calibrationPath, QString* error = nullptr);
    // Stops and joins every thread; safe to call at any time, any number of times.
    void stop();

    State state() const { return state_; }
    bool isActive() const { return state_ != State::Idle; }
    // Threads of this pipeline that are still running (0 after stop()).
    int runningThreads() const;

    // Kernel thread ids of the worker threads of the current or last run (for checking
    // that they really ended).
    std::vector<long> workerThreadIds() const;

    // GUI side: the newest items (null if none is waiting).
    CloudPtr takeCloud() { return cloudBox_.take().value_or(nullptr); }
    ScanPreviewPtr takeScanPreview() { return scanBox_.take().value_or(nullptr); }
    DecodedPreviewPtr takeDecodedPreview() { return decodedBox_.take().value_or(nullptr); }
    // The newest complete frame sequence of the current or last run.
    FramePtr latestSequence() const;
    // The calibration of the current or last run.
    CalibrationData calibration() const;

    // Decimation limit for the display copies (the exported cloud is always complete).
    void setDisplayLimit(int maxPoints);
    int displayLimit() const { return displayLimit_.load(); }

    // Items replaced in a mailbox before they were processed, since construction.
    long droppedSequences() const { return droppedSequences_; }

  signals:
    void started();
    void stopped();
    void cloudReady();
    void scanPreviewReady();
    void decodedPreviewReady();
    void failed(QString message);
    void projectorOpened(bool requiresPatternUpload);

  private:
    // `generation` identifies the run a late queued notification belongs to.
    void onScanFinished(unsigned generation);
    void onDrained(unsigned generation);

  private:
    bool setUp(const AppSettings& settings, const QString& calibrationPath, QString* error);
    void joinAll();
    void postCloud(CloudPtr c);
    void watch(QThread* thread);

    State state_ = State::Idle;
    unsigned generation_ = 0;
    bool continuous_ = true;
    QThread* scanThread_ = nullptr;
    QThread* decodeThread_ = nullptr;
    QThread* triangulateThread_ = nullptr;
    ScanWorker* scan_ = nullptr;
    DecoderWorker* decoder_ = nullptr;
    TriangulatorWorker* triangulator_ = nullptr;
    std::shared_ptr<TriangulatorCache> cache_;

    LatestMailbox<CloudPtr> cloudBox_;
    LatestMailbox<ScanPreviewPtr> scanBox_;
    LatestMailbox<DecodedPreviewPtr> decodedBox_;
    mutable std::mutex latestMutex_;
    FramePtr latestSequence_;
    std::vector<long> threadIds_;
    CalibrationData calibration_;
    std::atomic<int> displayLimit_{150000};
    long droppedSequences_ = 0;
};

}  // namespace sl::app
