// The calibration dialog (spec §3.1): live camera view, target settings, Snap (projects the 12
// Calibration patterns and captures them), a checkable list of sequences with their detection
// result and per-view errors, import/export of sequences, Calibrate in a worker thread with
// progress, the result view (detected points and residual arrows) and Save. Works offline
// with imported sequences when no camera or projector can be opened.
#pragma once

#include <atomic>
#include <memory>
#include <vector>

#include <QDialog>
#include <QImage>
#include <QString>

#include "core/calibration/calibrator.h"
#include "core/codec/codec.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QListWidget;
class QListWidgetItem;
class QPlainTextEdit;
class QProgressBar;
class QPushButton;
class QSpinBox;
class QThread;
class QTimer;

namespace sl {
class Camera;
class Projector;
}

namespace sl::app {

class CalibrationDialog : public QDialog {
    Q_OBJECT
public:
    // Opens the camera and projector configured in the application settings (camera/backend,
    // camera/id, projector/backend, projector/id, camera/shutter, trigger/delay); without them
    // the dialog works offline.
    explicit CalibrationDialog(QWidget* parent = nullptr);
    ~CalibrationDialog() override;

    // Scriptable parts of the workflow (the buttons call these).
    // Adds every sequence found under `dir` (either folder layout); returns how many were read.
    int importSequences(const QString& dir);
    // Writes every sequence as <dir>/seq_<i>/patternFrames_<j>.png. Returns false on failure.
    bool exportSequences(const QString& dir);
    // Captures one sequence (needs camera and projector). Returns false when not possible.
    bool snap();
    // Starts the calibration of the checked sequences in a worker thread; calibrationFinished
    // follows. Returns false if one is already running or nothing is checked.
    bool startCalibration();
    bool isCalibrating() const;
    // Saves the last result (calibration.xml, or .slcalib/.m by extension) and emits
    // calibrationSaved for .xml. Returns false (with a message box unless quiet) on failure.
    bool saveCalibration(const QString& path, bool quiet = false);

    void setTarget(const sl::TargetSpec& target);
    void setScreenSize(int width, int height);
    int sequenceCount() const;
    bool hasCamera() const { return camera_ != nullptr; }
    std::shared_ptr<const sl::CalibrationResult> result() const { return result_; }
    QString reportText() const;
    QString itemText(int i) const;
    bool itemChecked(int i) const;
    // What the view shows now (live frame, a sequence frame or a residual image).
    QImage viewImage() const;

signals:
    void calibrationSaved(const QString& path);
    void calibrationFinished(bool ok);

protected:
    void closeEvent(QCloseEvent* e) override;

private:
    struct Sequence {
        QString name;
        std::shared_ptr<const sl::FrameSequence> frames;  // null when unreadable
        QString error;
    };

    void buildUi();
    void openDevices();
    void loadSettings();
    void storeSettings() const;
    sl::CalibratorOptions options() const;
    void addSequenceItem(const Sequence& s, bool checked);
    void showImage(const cv::Mat& img);
    void showSelected();
    void updateLive();
    void onProgress(double fraction, const QString& stage);
    void onFinished(std::shared_ptr<const sl::CalibrationResult> result, std::vector<int> indices,
                    const QString& error);
    void setBusy(bool busy);
    void chooseImport();
    void chooseExport();
    void chooseSave();

    // Devices (GUI thread only).
    std::unique_ptr<sl::Camera> camera_;
    std::unique_ptr<sl::Projector> projector_;
    int delayMs_ = 100;
    double shutterMs_ = 16.666;

    std::vector<Sequence> sequences_;
    std::shared_ptr<const sl::CalibrationResult> result_;
    std::vector<int> resultIndex_;  // per sequence: index into result_->views, or -1
    QThread* worker_ = nullptr;
    std::atomic<bool> cancel_{false};
    QImage shown_;

    // Widgets.
    QLabel* view_ = nullptr;
    QComboBox* targetType_ = nullptr;
    QSpinBox* rows_ = nullptr;
    QSpinBox* cols_ = nullptr;
    QDoubleSpinBox* spacing_ = nullptr;
    QSpinBox* screenW_ = nullptr;
    QSpinBox* screenH_ = nullptr;
    QComboBox* method_ = nullptr;
    QComboBox* robust_ = nullptr;
    QDoubleSpinBox* radius_ = nullptr;
    QCheckBox* rejectOutliers_ = nullptr;
    QLineEdit* cameraFlags_ = nullptr;
    QLineEdit* projectorFlags_ = nullptr;
    QListWidget* list_ = nullptr;
    QProgressBar* progress_ = nullptr;
    QLabel* status_ = nullptr;
    QPlainTextEdit* report_ = nullptr;
    QPushButton* snapButton_ = nullptr;
    QPushButton* importButton_ = nullptr;
    QPushButton* exportButton_ = nullptr;
    QPushButton* calibrateButton_ = nullptr;
    QPushButton* saveButton_ = nullptr;
    QTimer* liveTimer_ = nullptr;
};

}  // namespace sl::app
