#include "app/calibration_dialog.h"

#include <chrono>
#include <filesystem>
#include <thread>

#include <QCheckBox>
#include <QCloseEvent>
#include <QComboBox>
#include <QDir>
#include <QDoubleSpinBox>
#include <QEventLoop>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QMessageBox>
#include <QPixmap>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSettings>
#include <QSplitter>
#include <QSpinBox>
#include <QThread>
#include <QTimer>
#include <QVBoxLayout>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/io/frame_sequence_io.h"
#include "core/util/log.h"
#include "devices/camera.h"
#include "devices/projector.h"

namespace sl::app {

namespace {

// Application settings keys read here (the main window's store).
constexpr const char* kCameraBackend = "camera/backend";
constexpr const char* kCameraId = "camera/id";
constexpr const char* kShutter = "camera/shutter";
constexpr const char* kProjectorBackend = "projector/backend";
constexpr const char* kProjectorId = "projector/id";
constexpr const char* kDelay = "trigger/delay";
// The dialog's own keys (the original read these but never wrote them, spec §7.1 item 2).
constexpr const char* kPattern = "calibration/pattern";
constexpr const char* kRows = "calibration/rows";
constexpr const char* kCols = "calibration/cols";
constexpr const char* kSpacing = "calibration/spacing";
constexpr const char* kScreenW = "calibration/screenWidth";
constexpr const char* kScreenH = "calibration/screenHeight";
constexpr const char* kMethod = "calibration/method";

struct Cancelled {};

QImage toQImage(const cv::Mat& m) {
    if (m.empty()) return {};
    if (m.type() == CV_8UC1)
        return QImage(m.data, m.cols, m.rows, int(m.step), QImage::Format_Grayscale8).copy();
    if (m.type() == CV_8UC3)
        return QImage(m.data, m.cols, m.rows, int(m.step), QImage::Format_BGR888).copy();
    return {};
}

QString fmt(double v) { return v < 0 ? QString("-") : QString::number(v, 'f', 3); }

}  // namespace

CalibrationDialog::CalibrationDialog(QWidget* parent) : QDialog(parent) {
    setWindowTitle(tr("Calibration"));
    buildUi();
    loadSettings();
    openDevices();
    liveTimer_ = new QTimer(this);
    connect(liveTimer_, &QTimer::timeout, this, [this] { updateLive(); });
    if (camera_) liveTimer_->start(std::max(30, int(delayMs_ + shutterMs_)));
}

CalibrationDialog::~CalibrationDialog() {
    cancel_ = true;
    if (worker_) {
        worker_->wait();
        delete worker_;
    }
    if (camera_) {
        try {
            camera_->stopCapture();
        } catch (const std::exception&) {
        }
    }
}

void CalibrationDialog::buildUi() {
    auto* root = new QHBoxLayout(this);
    auto* split = new QSplitter(Qt::Horizontal, this);
    root->addWidget(split);

    view_ = new QLabel(tr("No camera: import sequences to calibrate offline."), this);
    view_->setObjectName("calibrationView");
    view_->setAlignment(Qt::AlignCenter);
    view_->setMinimumSize(480, 380);
    view_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Ignored);
    view_->setStyleSheet("background: #202020; color: #c0c0c0;");
    split->addWidget(view_);

    auto* side = new QWidget(this);
    auto* col = new QVBoxLayout(side);
    split->addWidget(side);
    side->setMinimumWidth(400);
    split->setStretchFactor(0, 3);
    split->setStretchFactor(1, 1);

    auto* targetBox = new QGroupBox(tr("Target"), side);
    auto* tf = new QFormLayout(targetBox);
    targetType_ = new QComboBox(targetBox);
    targetType_->setObjectName("targetType");
    targetType_->addItem(tr("Checkerboard"), "checkerboard");
    targetType_->addItem(tr("Circles"), "circles");
    targetType_->addItem(tr("Asymmetric circles"), "acircles");
    rows_ = new QSpinBox(targetBox);
    rows_->setObjectName("rows");
    rows_->setRange(2, 100);
    cols_ = new QSpinBox(targetBox);
    cols_->setObjectName("cols");
    cols_->setRange(2, 100);
    spacing_ = new QDoubleSpinBox(targetBox);
    spacing_->setObjectName("spacing");
    spacing_->setRange(0.1, 1000);
    spacing_->setDecimals(2);
    spacing_->setSuffix(" mm");
    tf->addRow(tr("Type"), targetType_);
    tf->addRow(tr("Rows"), rows_);
    tf->addRow(tr("Columns"), cols_);
    tf->addRow(tr("Size"), spacing_);
    rows_->setToolTip(tr("Inner-corner rows (checkerboard) or circle rows"));
    cols_->setToolTip(tr("Inner-corner columns (checkerboard) or circles per row"));
    auto* screen = new QWidget(targetBox);
    auto* screenRow = new QHBoxLayout(screen);
    screenRow->setContentsMargins(0, 0, 0, 0);
    screenW_ = new QSpinBox(screen);
    screenW_->setObjectName("screenWidth");
    screenW_->setRange(16, 16384);
    screenH_ = new QSpinBox(screen);
    screenH_->setObjectName("screenHeight");
    screenH_->setRange(16, 16384);
    screenRow->addWidget(screenW_);
    screenRow->addWidget(new QLabel("x", screen));
    screenRow->addWidget(screenH_);
    tf->addRow(tr("Projector"), screen);
    col->addWidget(targetBox);

    auto* methodBox = new QGroupBox(tr("Method"), side);
    auto* mf = new QFormLayout(methodBox);
    method_ = new QComboBox(methodBox);
    method_->addItem(tr("Local homography"), "homography");
    method_->addItem(tr("RBF"), "rbf");
    robust_ = new QComboBox(methodBox);
    robust_->addItem("LMedS", "lmeds");
    robust_->addItem("RANSAC", "ransac");
    robust_->addItem(tr("Least squares"), "lsq");
    radius_ = new QDoubleSpinBox(methodBox);
    radius_->setRange(2, 100);
    radius_->setValue(10);
    radius_->setSuffix(" px");
    rejectOutliers_ = new QCheckBox(tr("Reject outlier views"), methodBox);
    rejectOutliers_->setChecked(true);
    const sl::CalibrationFlags defaults;
    cameraFlags_ = new QLineEdit(QString::fromStdString(sl::calibrationFlagsToString(defaults.camera)), methodBox);
    projectorFlags_ = new QLineEdit(QString::fromStdString(sl::calibrationFlagsToString(defaults.projector)), methodBox);
    cameraFlags_->setObjectName("cameraFlags");
    projectorFlags_->setObjectName("projectorFlags");
    method_->setObjectName("method");
    robust_->setObjectName("robust");
    radius_->setObjectName("radius");
    mf->addRow(tr("Mapping"), method_);
    mf->addRow(tr("Robust fit"), robust_);
    mf->addRow(tr("Window radius"), radius_);
    mf->addRow(rejectOutliers_);
    mf->addRow(tr("Camera flags"), cameraFlags_);
    mf->addRow(tr("Projector flags"), projectorFlags_);
    col->addWidget(methodBox);

    list_ = new QListWidget(side);
    list_->setObjectName("sequenceList");
    list_->setMinimumHeight(130);
    col->addWidget(new QLabel(tr("Sequences"), side));
    col->addWidget(list_, 1);
    connect(list_, &QListWidget::currentRowChanged, this, [this] { showSelected(); });

    auto* buttons = new QGridLayout();
    snapButton_ = new QPushButton(tr("&Snap"), side);
    importButton_ = new QPushButton(tr("&Import..."), side);
    exportButton_ = new QPushButton(tr("&Export..."), side);
    calibrateButton_ = new QPushButton(tr("&Calibrate"), side);
    saveButton_ = new QPushButton(tr("Sa&ve..."), side);
    auto* closeButton = new QPushButton(tr("Close"), side);
    snapButton_->setObjectName("snapButton");
    importButton_->setObjectName("importButton");
    exportButton_->setObjectName("exportButton");
    calibrateButton_->setObjectName("calibrateButton");
    saveButton_->setObjectName("saveButton");
    buttons->addWidget(snapButton_, 0, 0);
    buttons->addWidget(calibrateButton_, 0, 1);
    buttons->addWidget(importButton_, 1, 0);
    buttons->addWidget(exportButton_, 1, 1);
    buttons->addWidget(saveButton_, 2, 0);
    buttons->addWidget(closeButton, 2, 1);
    col->addLayout(buttons);
    connect(snapButton_, &QPushButton::clicked, this, [this] { snap(); });
    connect(importButton_, &QPushButton::clicked, this, [this] { chooseImport(); });
    connect(exportButton_, &QPushButton::clicked, this, [this] { chooseExport(); });
    connect(calibrateButton_, &QPushButton::clicked, this, [this] { startCalibration(); });
    connect(saveButton_, &QPushButton::clicked, this, [this] { chooseSave(); });
    connect(closeButton, &QPushButton::clicked, this, &QDialog::close);
    saveButton_->setEnabled(false);

    progress_ = new QProgressBar(side);
    progress_->setRange(0, 100);
    progress_->setValue(0);
    status_ = new QLabel(side);
    status_->setWordWrap(true);
    col->addWidget(progress_);
    col->addWidget(status_);

    report_ = new QPlainTextEdit(side);
    report_->setObjectName("report");
    report_->setReadOnly(true);
    report_->setLineWrapMode(QPlainTextEdit::NoWrap);
    QFont mono("Monospace");
    mono.setStyleHint(QFont::TypeWriter);
    mono.setPointSize(8);
    report_->setFont(mono);
    report_->setMinimumHeight(160);
    col->addWidget(report_, 1);
    resize(1360, 900);
}

void CalibrationDialog::loadSettings() {
    QSettings s;
    const QString pattern = s.value(kPattern, "checkerboard").toString();
    const int idx = targetType_->findData(pattern == "checkers" ? "checkerboard" : pattern);
    targetType_->setCurrentIndex(idx < 0 ? 0 : idx);
    rows_->setValue(s.value(kRows, 9).toInt());
    cols_->setValue(s.value(kCols, 13).toInt());
    spacing_->setValue(s.value(kSpacing, 10.0).toDouble());
    screenW_->setValue(s.value(kScreenW, 1824).toInt());
    screenH_->setValue(s.value(kScreenH, 1140).toInt());
    const int m = method_->findData(s.value(kMethod, "homography").toString());
    method_->setCurrentIndex(m < 0 ? 0 : m);
    delayMs_ = s.value(kDelay, 100).toInt();
    shutterMs_ = s.value(kShutter, 16.666).toDouble();
}

void CalibrationDialog::storeSettings() const {
    QSettings s;
    s.setValue(kPattern, targetType_->currentData());
    s.setValue(kRows, rows_->value());
    s.setValue(kCols, cols_->value());
    s.setValue(kSpacing, spacing_->value());
    s.setValue(kScreenW, screenW_->value());
    s.setValue(kScreenH, screenH_->value());
    s.setValue(kMethod, method_->currentData());
}

void CalibrationDialog::openDevices() {
    QSettings s;
    const std::string cb = s.value(kCameraBackend, "virtual").toString().toStdString();
    const std::string cid = s.value(kCameraId, "default").toString().toStdString();
    const std::string pb = s.value(kProjectorBackend, "virtual").toString().toStdString();
    const std::string pid = s.value(kProjectorId, "default").toString().toStdString();
    try {
        if (sl::CameraRegistry::instance().find(cb)) {
            camera_ = sl::CameraRegistry::instance().create(cb, cid, sl::TriggerMode::Software);
            sl::CameraSettings cs = camera_->settings();
            cs.shutterMs = shutterMs_;
            camera_->setSettings(cs);
            camera_->startCapture();
        }
    } catch (const std::exception& e) {
        camera_.reset();
        sl::logWarning(std::string("Calibration: no camera (") + e.what() + "); offline mode");
    }
    try {
        if (sl::ProjectorRegistry::instance().find(pb)) {
            projector_ = sl::ProjectorRegistry::instance().create(pb, pid);
            const cv::Size sz = projector_->screenSize();
            if (sz.width > 0 && sz.height > 0) setScreenSize(sz.width, sz.height);
            auto enc = sl::CodecRegistry::instance().createEncoder(
                "Calibration", {sz.width, sz.height, sl::CodecDir::Both});
            std::vector<cv::Mat> pats;
            for (int k = 0; k < enc->numPatterns(); ++k) pats.push_back(enc->fullPattern(k));
            if (!projector_->requiresPatternUpload()) projector_->setPatterns(pats);
            projector_->displayWhite();
        }
    } catch (const std::exception& e) {
        projector_.reset();
        sl::logWarning(std::string("Calibration: no projector (") + e.what() + ")");
    }
    snapButton_->setEnabled(camera_ && projector_);
    if (!camera_ || !projector_)
        status_->setText(tr("Offline: no camera/projector. Import sequences to calibrate."));
}

void CalibrationDialog::setTarget(const sl::TargetSpec& t) {
    const int idx = targetType_->findData(QString::fromStdString(sl::toString(t.type)));
    targetType_->setCurrentIndex(idx < 0 ? 0 : idx);
    rows_->setValue(t.rows);
    cols_->setValue(t.cols);
    spacing_->setValue(t.spacing);
}

void CalibrationDialog::setScreenSize(int w, int h) {
    screenW_->setValue(w);
    screenH_->setValue(h);
}

int CalibrationDialog::sequenceCount() const { return int(sequences_.size()); }
QString CalibrationDialog::reportText() const { return report_->toPlainText(); }
QString CalibrationDialog::itemText(int i) const {
    return i >= 0 && i < list_->count() ? list_->item(i)->text() : QString();
}
bool CalibrationDialog::itemChecked(int i) const {
    return i >= 0 && i < list_->count() && list_->item(i)->checkState() == Qt::Checked;
}
QImage CalibrationDialog::viewImage() const { return shown_; }

void CalibrationDialog::addSequenceItem(const Sequence& s, bool checked) {
    auto* item = new QListWidgetItem(s.error.isEmpty() ? s.name : s.name + " - " + s.error, list_);
    item->setFlags(item->flags() | Qt::ItemIsUserCheckable);
    item->setCheckState(checked ? Qt::Checked : Qt::Unchecked);
    resultIndex_.push_back(-1);
}

int CalibrationDialog::importSequences(const QString& dir) {
    std::vector<std::string> folders;
    try {
        folders = sl::listSequenceFolders(dir.toStdString());
    } catch (const std::exception& e) {
        status_->setText(tr("Import failed: %1").arg(e.what()));
        return 0;
    }
    int n = 0;
    for (const auto& f : folders) {
        Sequence s;
        s.name = QFileInfo(QString::fromStdString(f)).fileName();
        try {
            s.frames = std::make_shared<const sl::FrameSequence>(sl::readFrameSequence(f));
            ++n;
        } catch (const std::exception& e) {
            s.error = QString::fromUtf8(e.what());
        }
        sequences_.push_back(s);
        addSequenceItem(s, s.frames != nullptr);
    }
    status_->setText(tr("Imported %1 sequence(s) from %2").arg(n).arg(dir));
    if (list_->count() > 0 && list_->currentRow() < 0) list_->setCurrentRow(0);
    return n;
}

bool CalibrationDialog::exportSequences(const QString& dir) {
    try {
        int k = 0;
        for (const auto& s : sequences_) {
            if (!s.frames) continue;
            const std::string sub = (QDir(dir).filePath(QString("seq_%1").arg(k++))).toStdString();
            sl::writeFrameSequence(sub, *s.frames, "patternFrames_", ".png");
        }
        status_->setText(tr("Exported %1 sequence(s) to %2").arg(k).arg(dir));
        return true;
    } catch (const std::exception& e) {
        QMessageBox::warning(this, tr("Export sequences"), QString::fromUtf8(e.what()));
        return false;
    }
}

bool CalibrationDialog::snap() {
    if (!camera_ || !projector_ || isCalibrating()) return false;
    liveTimer_->stop();
    snapButton_->setEnabled(false);
    auto wait = [](int ms) {
        if (ms <= 0) return;
        QEventLoop loop;
        QTimer::singleShot(ms, &loop, &QEventLoop::quit);
        loop.exec();
    };
    sl::FrameSequence frames;
    bool ok = true;
    try {
        const int n = sl::CodecRegistry::instance()
                          .createEncoder("Calibration", {screenW_->value(), screenH_->value(), sl::CodecDir::Both})
                          ->numPatterns();
        for (int k = 0; k < n && ok; ++k) {
            projector_->displayPattern(k);
            wait(delayMs_);
            auto f = camera_->getFrame(std::chrono::milliseconds(int(2000 + shutterMs_)));
            if (!f) {
                ok = false;
                status_->setText(tr("Snap: camera timeout at pattern %1").arg(k));
                break;
            }
            frames.push_back(f->image.clone());
            showImage(frames.back());
        }
    } catch (const std::exception& e) {
        ok = false;
        status_->setText(tr("Snap failed: %1").arg(e.what()));
    }
    try {
        projector_->displayWhite();
    } catch (const std::exception&) {
    }
    if (ok) {
        Sequence s;
        s.name = tr("Sequence %1").arg(sequences_.size() + 1);
        s.frames = std::make_shared<const sl::FrameSequence>(std::move(frames));
        sequences_.push_back(s);
        addSequenceItem(s, true);
        status_->setText(tr("Captured %1").arg(s.name));
    }
    snapButton_->setEnabled(true);
    liveTimer_->start();
    return ok;
}

sl::CalibratorOptions CalibrationDialog::options() const {
    sl::CalibratorOptions o;
    o.target.type = sl::parseTargetType(targetType_->currentData().toString().toStdString());
    o.target.rows = rows_->value();
    o.target.cols = cols_->value();
    o.target.spacing = spacing_->value();
    o.screenSize = {screenW_->value(), screenH_->value()};
    o.mapping.method = sl::parseMappingMethod(method_->currentData().toString().toStdString());
    o.mapping.robust = sl::parseRobustFit(robust_->currentData().toString().toStdString());
    o.mapping.windowRadius = radius_->value();
    o.rejectOutliers = rejectOutliers_->isChecked();
    o.flags.camera = sl::parseCalibrationFlags(cameraFlags_->text().toStdString());
    o.flags.projector = sl::parseCalibrationFlags(projectorFlags_->text().toStdString());
    return o;
}

bool CalibrationDialog::isCalibrating() const { return worker_ != nullptr; }

bool CalibrationDialog::startCalibration() {
    if (isCalibrating()) return false;
    sl::CalibratorOptions o;
    try {
        o = options();
    } catch (const std::exception& e) {
        QMessageBox::warning(this, tr("Calibrate"), QString::fromUtf8(e.what()));
        return false;
    }
    std::vector<int> indices;
    std::vector<Sequence> chosen;
    for (int i = 0; i < int(sequences_.size()); ++i)
        if (itemChecked(i) && sequences_[size_t(i)].frames) {
            indices.push_back(i);
            chosen.push_back(sequences_[size_t(i)]);
        }
    if (chosen.empty()) {
        status_->setText(tr("Nothing to calibrate: check at least one sequence"));
        return false;
    }
    storeSettings();
    cancel_ = false;
    setBusy(true);
    report_->setPlainText(tr("Calibrating %1 sequence(s)...").arg(chosen.size()));
    worker_ = QThread::create([this, o, chosen, indices] {
        std::shared_ptr<const sl::CalibrationResult> res;
        QString error;
        try {
            sl::Calibrator cal(o);
            for (const auto& s : chosen) cal.addSequence(*s.frames, s.name.toStdString());
            res = std::make_shared<const sl::CalibrationResult>(
                cal.calibrate([this](double f, const std::string& stage) {
                    if (cancel_) throw Cancelled{};
                    const QString st = QString::fromStdString(stage);
                    QMetaObject::invokeMethod(this, [this, f, st] { onProgress(f, st); },
                                              Qt::QueuedConnection);
                }));
        } catch (const Cancelled&) {
            error = tr("cancelled");
        } catch (const std::exception& e) {
            error = QString::fromUtf8(e.what());
        }
        QMetaObject::invokeMethod(this, [this, res, indices, error] { onFinished(res, indices, error); },
                                  Qt::QueuedConnection);
    });
    worker_->start();
    return true;
}

void CalibrationDialog::onProgress(double f, const QString& stage) {
    progress_->setValue(int(100 * f));
    status_->setText(stage);
}

void CalibrationDialog::onFinished(std::shared_ptr<const sl::CalibrationResult> res,
                                   std::vector<int> indices, const QString& error) {
    if (worker_) {
        worker_->wait();
        delete worker_;
        worker_ = nullptr;
    }
    setBusy(false);
    if (!res) {
        progress_->setValue(0);
        status_->setText(tr("Calibration failed"));
        report_->setPlainText(tr("Calibration failed:\n%1").arg(error));
        emit calibrationFinished(false);
        return;
    }
    result_ = res;
    std::fill(resultIndex_.begin(), resultIndex_.end(), -1);
    for (size_t k = 0; k < indices.size() && k < res->views.size(); ++k) {
        const int i = indices[k];
        resultIndex_[size_t(i)] = int(k);
        const sl::CalibrationView& v = res->views[k];
        QString text = sequences_[size_t(i)].name + " - " + QString::fromStdString(sl::toString(v.status));
        if (v.status == sl::ViewStatus::Used || v.status == sl::ViewStatus::Rejected)
            text += tr(": %1 points, camera %2 px, projector %3 px")
                        .arg(v.mappedPoints)
                        .arg(fmt(v.cameraError))
                        .arg(fmt(v.projectorError));
        else if (!v.message.empty())
            text += ": " + QString::fromStdString(v.message);
        list_->item(i)->setText(text);
        // Views that could not be used are unchecked (as the original did for failed detections).
        if (v.status != sl::ViewStatus::Used) list_->item(i)->setCheckState(Qt::Unchecked);
    }
    progress_->setValue(100);
    status_->setText(tr("Calibrated: camera %1 px, projector %2 px, stereo %3 px")
                         .arg(fmt(res->data.cam_error))
                         .arg(fmt(res->data.proj_error))
                         .arg(fmt(res->data.stereo_error)));
    report_->setPlainText(QString::fromStdString(res->report()));
    saveButton_->setEnabled(true);
    showSelected();
    emit calibrationFinished(true);
}

void CalibrationDialog::setBusy(bool busy) {
    calibrateButton_->setEnabled(!busy);
    importButton_->setEnabled(!busy);
    snapButton_->setEnabled(!busy && camera_ && projector_);
    saveButton_->setEnabled(!busy && result_);
}

void CalibrationDialog::showImage(const cv::Mat& img) {
    shown_ = toQImage(img);
    if (shown_.isNull()) return;
    view_->setPixmap(QPixmap::fromImage(shown_).scaled(view_->size(), Qt::KeepAspectRatio,
                                                        Qt::SmoothTransformation));
}

void CalibrationDialog::showSelected() {
    const int i = list_->currentRow();
    if (i < 0 || i >= int(sequences_.size())) return;
    if (result_ && resultIndex_[size_t(i)] >= 0) {
        const cv::Mat img = result_->residualImage(size_t(resultIndex_[size_t(i)]), 10.0);
        if (!img.empty()) {
            showImage(img);
            return;
        }
    }
    const auto& s = sequences_[size_t(i)];
    if (s.frames && !s.frames->empty()) showImage(s.frames->front());
}

void CalibrationDialog::updateLive() {
    if (!camera_ || isCalibrating()) return;
    // While a sequence is selected the view shows it; the live view takes over otherwise.
    if (list_->currentRow() >= 0) return;
    try {
        auto f = camera_->getFrame(std::chrono::milliseconds(200));
        if (f) showImage(f->image);
    } catch (const std::exception& e) {
        status_->setText(tr("Camera: %1").arg(e.what()));
        liveTimer_->stop();
    }
}

void CalibrationDialog::chooseImport() {
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Import calibration sequences"));
    if (!dir.isEmpty()) importSequences(dir);
}

void CalibrationDialog::chooseExport() {
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Export calibration sequences"));
    if (!dir.isEmpty()) exportSequences(dir);
}

void CalibrationDialog::chooseSave() {
    const QString path = QFileDialog::getSaveFileName(
        this, tr("Save calibration"), QDir::home().filePath("calibration.xml"),
        tr("Calibration (*.xml);;SLStudio text (*.slcalib);;MATLAB (*.m)"));
    if (!path.isEmpty()) saveCalibration(path);
}

bool CalibrationDialog::saveCalibration(const QString& path, bool quiet) {
    if (!result_) return false;
    try {
        result_->data.exportAs(path.toStdString());
    } catch (const std::exception& e) {
        if (!quiet) QMessageBox::warning(this, tr("Save calibration"), QString::fromUtf8(e.what()));
        status_->setText(tr("Save failed: %1").arg(e.what()));
        return false;
    }
    status_->setText(tr("Saved %1").arg(path));
    if (path.endsWith(".xml", Qt::CaseInsensitive)) emit calibrationSaved(QFileInfo(path).absoluteFilePath());
    return true;
}

void CalibrationDialog::closeEvent(QCloseEvent* e) {
    if (isCalibrating()) {
        cancel_ = true;
        status_->setText(tr("Stopping the calibration..."));
    }
    QDialog::closeEvent(e);
}

}  // namespace sl::app
