// The decode and triangulation stages. Each lives on its own QThread and owns a one-slot
// mailbox: post() (callable from any thread, typically through a signal with
// Qt::DirectConnection) replaces whatever is waiting and queues one wake-up only when the
// slot was empty, so a slow stage always processes the newest item and never builds a queue.
#pragma once

#include <QObject>
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "app/mailbox.h"
#include "app/payloads.h"
#include "core/calibration/calibration_data.h"
#include "core/triangulation/triangulator.h"

namespace sl::app {

class DecoderWorker : public QObject {
    Q_OBJECT
  public:
    // Throws CodecError for an unknown codec or unsupported direction.
    DecoderWorker(const std::string& codec, CodecDir dir, const CalibrationData& calibration);
    ~DecoderWorker() override;

    std::function<void(DecodedPreviewPtr)> onPreview;  // called on the decoder thread
    long dropped() const { return inbox_.dropped(); }
    int numPatterns() const;

  public slots:
    void post(sl::app::FramePtr frames);
    // Processes what is still waiting, then passes the end of input downstream.
    void finishInput();

  signals:
    void decoded(sl::app::DecodedPtr maps);
    void inputFinished();

  private slots:
    void drain();

  private:
    LatestMailbox<FramePtr> inbox_;
    std::unique_ptr<Decoder> decoder_;
    std::string codec_;
    double rangeU_, rangeV_;
    int errors_ = 0;
};

// Shares one Triangulator between runs with the same calibration: building the per-pixel
// rays takes a while and Start/Stop should not pay for it every time.
class TriangulatorCache {
  public:
    std::shared_ptr<const Triangulator> get(const std::string& key, const CalibrationData& c,
                                            const TriangulatorOptions& options);

  private:
    std::mutex mutex_;
    std::string key_;
    std::shared_ptr<const Triangulator> triangulator_;
};

class TriangulatorWorker : public QObject {
    Q_OBJECT
  public:
    TriangulatorWorker(std::shared_ptr<TriangulatorCache> cache, std::string calibrationKey,
                       const CalibrationData& calibration,
                       const TriangulatorOptions& options = {});
    ~TriangulatorWorker() override;

    // Decimation limit for the display copy (export always uses the full cloud). Thread-safe.
    void setDisplayLimit(int maxPoints) { displayLimit_.store(maxPoints); }
    // When set, every cloud is also written as PLY into this folder.
    void setCloudFolder(const std::string& folder) { cloudFolder_ = folder; }
    long dropped() const { return inbox_.dropped(); }

  public slots:
    void post(sl::app::DecodedPtr maps);
    void finishInput();
    // Builds (or fetches from the cache) the triangulator, so the first sequence need not
    // wait for it.
    void prepare();

  signals:
    void cloudReady(sl::app::CloudPtr cloud);
    void inputFinished();

  private slots:
    void drain();

  private:
    LatestMailbox<DecodedPtr> inbox_;
    std::shared_ptr<TriangulatorCache> cache_;
    std::string key_;
    CalibrationData calibration_;
    TriangulatorOptions options_;
    std::shared_ptr<const Triangulator> triangulator_;
    std::atomic<int> displayLimit_{150000};
    std::string cloudFolder_;
    int errors_ = 0;
};

// The decimated display copy of a cloud: a regular grid stride so the points stay evenly
// spread, at most about `maxPoints` finite points.
std::shared_ptr<const DisplayCloud> makeDisplayCloud(const PointCloud& cloud, int maxPoints);

}  // namespace sl::app
