#include "app/pipeline.h"

#include <sys/syscall.h>
#include <unistd.h>

#include <QDateTime>
#include <QDir>
#include <QFileInfo>
#include <filesystem>

#include "app/scan_worker.h"
#include "app/stage_workers.h"
#include "core/error.h"
#include "core/util/log.h"

namespace sl::app {

namespace {
void registerTypes() {
    static const bool done = [] {
        qRegisterMetaType<FramePtr>("sl::app::FramePtr");
        qRegisterMetaType<DecodedPtr>("sl::app::DecodedPtr");
        qRegisterMetaType<CloudPtr>("sl::app::CloudPtr");
        return true;
    }();
    (void)done;
}

// Joins a thread whose event loop was asked to quit, then deletes the worker and the thread.
template <class Worker>
void finish(QThread*& thread, Worker*& worker) {
    if (thread) {
        thread->quit();
        thread->wait();
    }
    delete worker;
    worker = nullptr;
    delete thread;
    thread = nullptr;
}

std::string calibrationKey(const std::string& path) {
    std::error_code ec;
    const auto stamp = std::filesystem::last_write_time(path, ec);
    return path + "@" + (ec ? std::string("?") : std::to_string(stamp.time_since_epoch().count()));
}
}  // namespace

Pipeline::Pipeline(QObject* parent)
    : QObject(parent), cache_(std::make_shared<TriangulatorCache>()) {
    registerTypes();
}

Pipeline::~Pipeline() {
    stop();
}

int Pipeline::runningThreads() const {
    int n = 0;
    for (QThread* t : {scanThread_, decodeThread_, triangulateThread_})
        if (t && t->isRunning()) ++n;
    return n;
}

FramePtr Pipeline::latestSequence() const {
    std::lock_guard<std::mutex> lock(latestMutex_);
    return latestSequence_;
}

std::vector<long> Pipeline::workerThreadIds() const {
    std::lock_guard<std::mutex> lock(latestMutex_);
    return threadIds_;
}

void Pipeline::watch(QThread* thread) {
    connect(
        thread, &QThread::started, this,
        [this] {
            const long tid = static_cast<long>(::syscall(SYS_gettid));
            std::lock_guard<std::mutex> lock(latestMutex_);
            threadIds_.push_back(tid);
        },
        Qt::DirectConnection);
}

CalibrationData Pipeline::calibration() const {
    return calibration_;
}

void Pipeline::setDisplayLimit(int maxPoints) {
    displayLimit_.store(maxPoints);
    if (triangulator_) triangulator_->setDisplayLimit(maxPoints);
}

void Pipeline::postCloud(CloudPtr c) {
    if (cloudBox_.put(std::move(c)))
        QMetaObject::invokeMethod(
            this, [this] { emit cloudReady(); }, Qt::QueuedConnection);
}

bool Pipeline::setUp(const AppSettings& settings, const QString& calibrationPath, QString* error) {
    const std::string calPath = calibrationPath.isEmpty() ? settings.effectiveCalibrationPath()
                                                          : calibrationPath.toStdString();
    try {
        if (calPath.empty())
            throw CalibrationError(
                "no calibration: load one (Calibration > Load) or install "
                "the default virtual rig");
        calibration_ = CalibrationData::load(calPath);
        decoder_ = new DecoderWorker(settings.codec, settings.direction, calibration_);
    } catch (const std::exception& e) {
        if (error) *error = QString::fromStdString(e.what());
        logError(std::string("Start: ") + e.what());
        delete decoder_;
        decoder_ = nullptr;
        return false;
    }
    TriangulatorOptions triangulation;
    triangulation.correctProjectorDistortion = settings.correctProjectorDistortion;
    triangulator_ =
        new TriangulatorWorker(cache_, calibrationKey(calPath), calibration_, triangulation);
    triangulator_->setDisplayLimit(displayLimit_.load());
    if (settings.writeClouds) {
        const QString dir =
            QDir(settings.outputFolder)
                .filePath("clouds_" + QDateTime::currentDateTime().toString("yyyyMMdd_HHmmss"));
        triangulator_->setCloudFolder(dir.toStdString());
    }

    decodeThread_ = new QThread;
    decodeThread_->setObjectName("slstudio-decode");
    triangulateThread_ = new QThread;
    triangulateThread_->setObjectName("slstudio-triangulate");
    decoder_->moveToThread(decodeThread_);
    triangulator_->moveToThread(triangulateThread_);

    // Hand-offs: direct connections into the thread-safe mailboxes (the wake-ups inside
    // post() are queued to the receiving thread).
    connect(decoder_, &DecoderWorker::decoded, triangulator_, &TriangulatorWorker::post,
            Qt::DirectConnection);
    connect(
        triangulator_, &TriangulatorWorker::cloudReady, this,
        [this](CloudPtr c) { postCloud(std::move(c)); }, Qt::DirectConnection);
    decoder_->onPreview = [this](DecodedPreviewPtr p) {
        if (decodedBox_.put(std::move(p)))
            QMetaObject::invokeMethod(
                this, [this] { emit decodedPreviewReady(); }, Qt::QueuedConnection);
    };
    // The end-of-input chain for single shots and reconstruction.
    connect(decoder_, &DecoderWorker::inputFinished, triangulator_,
            &TriangulatorWorker::finishInput, Qt::QueuedConnection);
    const unsigned gen = ++generation_;
    connect(
        triangulator_, &TriangulatorWorker::inputFinished, this, [this, gen] { onDrained(gen); },
        Qt::QueuedConnection);

    {
        std::lock_guard<std::mutex> lock(latestMutex_);
        threadIds_.clear();
    }
    // A cloud the GUI has not taken from the previous run is not part of this one.
    cloudBox_.clear();
    watch(decodeThread_);
    watch(triangulateThread_);
    decodeThread_->start();
    triangulateThread_->start();
    QMetaObject::invokeMethod(triangulator_, &TriangulatorWorker::prepare, Qt::QueuedConnection);
    return true;
}

bool Pipeline::start(const AppSettings& settings, QString* error) {
    stop();
    if (!setUp(settings, QString(), error)) return false;
    continuous_ = settings.continuous;

    scan_ = new ScanWorker(settings, calibration_);
    scanThread_ = new QThread;
    scanThread_->setObjectName("slstudio-scan");
    scan_->moveToThread(scanThread_);
    connect(scan_, &ScanWorker::sequenceCaptured, decoder_, &DecoderWorker::post,
            Qt::DirectConnection);
    connect(
        scan_, &ScanWorker::sequenceCaptured, this,
        [this](FramePtr f) {
            std::lock_guard<std::mutex> lock(latestMutex_);
            latestSequence_ = std::move(f);
        },
        Qt::DirectConnection);
    scan_->onPreview = [this](ScanPreviewPtr p) {
        if (scanBox_.put(std::move(p)))
            QMetaObject::invokeMethod(
                this, [this] { emit scanPreviewReady(); }, Qt::QueuedConnection);
    };
    connect(scan_, &ScanWorker::failed, this, &Pipeline::failed, Qt::QueuedConnection);
    connect(scan_, &ScanWorker::projectorOpened, this, &Pipeline::projectorOpened,
            Qt::QueuedConnection);
    const unsigned gen = generation_;
    connect(
        scan_, &ScanWorker::finished, this, [this, gen] { onScanFinished(gen); },
        Qt::QueuedConnection);

    watch(scanThread_);
    scanThread_->start(QThread::HighPriority);
    QMetaObject::invokeMethod(scan_, &ScanWorker::run, Qt::QueuedConnection);
    state_ = State::Scanning;
    emit started();
    return true;
}

bool Pipeline::reconstruct(FrameSequence frames, const AppSettings& settings,
                           const QString& calibrationPath, QString* error) {
    stop();
    if (!setUp(settings, calibrationPath, error)) return false;
    if (static_cast<int>(frames.size()) != decoder_->numPatterns()) {
        const QString msg = QString("the folder holds %1 frames but codec %2 (%3) needs %4")
                                .arg(frames.size())
                                .arg(QString::fromStdString(settings.codec))
                                .arg(QString::fromStdString(toString(settings.direction)))
                                .arg(decoder_->numPatterns());
        if (error) *error = msg;
        logError("Reconstruct: " + msg.toStdString());
        joinAll();
        return false;
    }
    auto payload = std::make_shared<FramePayload>();
    payload->frames = std::move(frames);
    payload->sequence = 1;
    {
        std::lock_guard<std::mutex> lock(latestMutex_);
        latestSequence_ = payload;
    }
    continuous_ = false;
    state_ = State::Draining;
    emit started();
    decoder_->post(payload);
    QMetaObject::invokeMethod(decoder_, &DecoderWorker::finishInput, Qt::QueuedConnection);
    return true;
}

void Pipeline::onScanFinished(unsigned generation) {
    if (generation != generation_ || state_ != State::Scanning) return;
    // The scan loop ended by itself (single shot or device error): let the last sequence
    // through the other stages, then shut down.
    state_ = State::Draining;
    if (decoder_)
        QMetaObject::invokeMethod(decoder_, &DecoderWorker::finishInput, Qt::QueuedConnection);
    else
        stop();
}

void Pipeline::onDrained(unsigned generation) {
    if (generation != generation_ || state_ != State::Draining) return;
    stop();
}

void Pipeline::joinAll() {
    if (scan_) scan_->requestStop();
    finish(scanThread_, scan_);
    if (decoder_) droppedSequences_ += decoder_->dropped();
    finish(decodeThread_, decoder_);
    finish(triangulateThread_, triangulator_);
}

void Pipeline::stop() {
    if (state_ == State::Idle && !scanThread_ && !decodeThread_ && !triangulateThread_) return;
    joinAll();
    scanBox_.clear();
    decodedBox_.clear();
    state_ = State::Idle;
    emit stopped();
}

}  // namespace sl::app
