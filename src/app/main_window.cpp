#include "app/main_window.h"

#include <QAction>
#include <QActionGroup>
#include <QApplication>
#include <QCloseEvent>
#include <QDir>
#include <QDockWidget>
#include <QFile>
#include <QFileDialog>
#include <QFileInfo>
#include <QLabel>
#include <QMenuBar>
#include <QMessageBox>
#include <QRegExp>
#include <QSaveFile>
#include <QSettings>
#include <QStatusBar>
#include <QThread>
#include <QToolBar>
#include <algorithm>
#include <filesystem>

#include "app/calibration_dialog.h"
#include "app/cloud_view.h"
#include "app/panels.h"
#include "app/pipeline.h"
#include "app/preferences_dialog.h"
#include "core/calibration/calibration_data.h"
#include "core/error.h"
#include "core/io/frame_sequence_io.h"
#include "core/io/point_cloud_io.h"
#include "core/util/log.h"
#include "core/util/simd_dispatch.h"
#include "devices/projector.h"

namespace sl::app {

namespace {
QIcon icon(const char* name) {
    return QIcon(QString(":/icons/%1.svg").arg(name));
}
QString fmt(double v, int decimals = 1) {
    return QString::number(v, 'f', decimals);
}
}  // namespace

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent), store_(openSettings()) {
    setWindowTitle(tr("SLStudio"));
    setWindowIcon(icon("slstudio"));
    clock_.start();
    displayTimer_.setSingleShot(true);
    connect(&displayTimer_, &QTimer::timeout, this, &MainWindow::displayPending);

    // The log panel goes first so that warnings about stored settings reach it.
    log_ = new LogPanel;
    log_->setObjectName("logPanel");
    settings_ = AppSettings::load(*store_);

    pipeline_ = new Pipeline(this);
    view_ = new CloudView(this);
    view_->setObjectName("cloudView");
    setCentralWidget(view_);
    view_->setColorByDepth(settings_.colorByDepth);

    buildActions();
    buildDocks();
    buildMenus();

    stateLabel_ = new QLabel(tr("Idle"));
    rateLabel_ = new QLabel(tr("PCPS: -"));
    timesLabel_ = new QLabel(tr("capture - | decode - | triangulate - | render -"));
    rateLabel_->setObjectName("rateLabel");
    timesLabel_->setObjectName("timesLabel");
    statusBar()->addWidget(stateLabel_);
    statusBar()->addPermanentWidget(timesLabel_);
    statusBar()->addPermanentWidget(rateLabel_);

    connect(pipeline_, &Pipeline::cloudReady, this, &MainWindow::onCloudReady);
    connect(pipeline_, &Pipeline::scanPreviewReady, this, &MainWindow::onScanPreview);
    connect(pipeline_, &Pipeline::decodedPreviewReady, this, &MainWindow::onDecodedPreview);
    connect(pipeline_, &Pipeline::started, this, &MainWindow::updateActions);
    connect(pipeline_, &Pipeline::stopped, this, &MainWindow::updateActions);
    connect(pipeline_, &Pipeline::failed, this,
            [this](const QString& msg) { statusBar()->showMessage(msg, 10000); });
    connect(pipeline_, &Pipeline::projectorOpened, this, [this](bool needsUpload) {
        projectorNeedsUpload_ = needsUpload;
        updateActions();
    });
    connect(view_, &CloudView::cloudDisplayed, this, [this](double ms) {
        lastRenderMs_ = ms;
        updateStatus();
    });
    connect(view_, &CloudView::rendererKnown, this, [this](const QString& name, bool software) {
        const int limit = settings_.maxDisplayPoints > 0 ? settings_.maxDisplayPoints
                                                         : (software ? 100000 : 2000000);
        pipeline_->setDisplayLimit(limit);
        logInfo("View: OpenGL renderer " + name.toStdString() + "; drawing at most " +
                std::to_string(limit) + " points per cloud");
    });
    pipeline_->setDisplayLimit(settings_.maxDisplayPoints > 0 ? settings_.maxDisplayPoints
                                                              : 100000);

    restoreGeometry(store_->value("geometry/mainwindow").toByteArray());
    restoreState(store_->value("state/mainwindow").toByteArray());
    if (!store_->contains("geometry/mainwindow")) resize(1200, 800);
    refreshRig();
    updateActions();
    logInfo("SLStudio ready: camera " + settings_.cameraBackend + "/" + settings_.cameraId +
            ", projector " + settings_.projectorBackend + "/" + settings_.projectorId + ", codec " +
            settings_.codec + "; " + simd::levelName(simd::maxLevel()) + " kernels");
}

MainWindow::~MainWindow() {
    pipeline_->stop();
}

void MainWindow::closeEvent(QCloseEvent* e) {
    pipeline_->stop();
    store_->setValue("geometry/mainwindow", saveGeometry());
    store_->setValue("state/mainwindow", saveState());
    store_->sync();
    e->accept();
}

QAction* MainWindow::action(const QString& objectName) const {
    return findChild<QAction*>(objectName);
}

void MainWindow::buildActions() {
    auto make = [this](const QString& name, const QString& text, const char* iconName,
                       const QKeySequence& key, auto slot) {
        auto* a = new QAction(text, this);
        a->setObjectName(name);
        if (iconName) a->setIcon(icon(iconName));
        if (!key.isEmpty()) a->setShortcut(key);
        connect(a, &QAction::triggered, this, slot);
        return a;
    };
    make("actionPreferences", tr("&Preferences..."), "preferences", QKeySequence::Preferences,
         [this] { showPreferences(); });
    make("actionAbout", tr("&About SLStudio"), nullptr, QKeySequence(), [this] {
        QMessageBox::about(this, tr("About SLStudio"),
                           tr("<b>SLStudio %1</b><p>Real-time structured-light 3-D scanning: "
                              "pattern codecs, projector-camera calibration and triangulation, "
                              "with a virtual scanner for use without hardware.</p>")
                               .arg(QApplication::applicationVersion()));
    });
    make("actionQuit", tr("&Quit"), nullptr, QKeySequence::Quit, [this] { close(); });
    make("actionStart", tr("&Start"), "start", QKeySequence(Qt::Key_F5), [this] { startScan(); });
    make("actionStop", tr("S&top"), "stop", QKeySequence(Qt::SHIFT + Qt::Key_F5),
         [this] { stopScan(); });
    make("actionSingleScan", tr("Si&ngle scan"), "single", QKeySequence(Qt::Key_F6),
         [this] { singleScan(); });
    make("actionSavePointCloud", tr("Save &point cloud..."), "save", QKeySequence::Save,
         [this] { savePointCloud(); });
    make("actionSaveScreenshot", tr("Save scree&nshot..."), "screenshot", QKeySequence(),
         [this] { saveScreenshot(); });
    make("actionSaveFrameSequence", tr("Save &frame sequence..."), nullptr, QKeySequence(),
         [this] { saveFrameSequence(); });
    make("actionReconstructFolder", tr("&Reconstruct from folder..."), nullptr,
         QKeySequence(Qt::CTRL + Qt::Key_O), [this] { reconstructFromFolder(); });
    make("actionLoadCalibration", tr("&Load calibration..."), nullptr, QKeySequence(),
         [this] { loadCalibration(); });
    make("actionExportCalibration", tr("&Export calibration..."), nullptr, QKeySequence(),
         [this] { exportCalibration(); });
    make("actionPerformCalibration", tr("&Perform calibration..."), "calibration", QKeySequence(),
         [this] { performCalibration(); });
    make("actionUploadScanPatterns", tr("Upload &scan patterns"), nullptr, QKeySequence(),
         [this] { uploadPatterns(false); });
    make("actionUploadCalibrationPatterns", tr("Upload &calibration patterns"), nullptr,
         QKeySequence(), [this] { uploadPatterns(true); });
    make("actionResetView", tr("&Reset view"), "resetview", QKeySequence(Qt::Key_R),
         [this] { view_->resetView(); });

    auto* update = make("actionUpdatePointClouds", tr("&Update point clouds"), nullptr,
                        QKeySequence(), [this](bool on) {
                            settings_.updateClouds = on;
                            store_->setValue(keys::updateClouds, on);
                            if (on && lastCloud_) view_->setCloud(lastCloud_->display);
                        });
    update->setCheckable(true);
    update->setChecked(settings_.updateClouds);

    auto* group = new QActionGroup(this);
    auto* byShading = make("actionColorShading", tr("Colour by &shading"), nullptr,
                           QKeySequence(Qt::Key_1), [this] {
                               settings_.colorByDepth = false;
                               store_->setValue(keys::colorBy, "shading");
                               view_->setColorByDepth(false);
                           });
    auto* byDepth =
        make("actionColorDepth", tr("Colour by &depth"), nullptr, QKeySequence(Qt::Key_2), [this] {
            settings_.colorByDepth = true;
            store_->setValue(keys::colorBy, "depth");
            view_->setColorByDepth(true);
        });
    for (QAction* a : {byShading, byDepth}) {
        a->setCheckable(true);
        group->addAction(a);
    }
    (settings_.colorByDepth ? byDepth : byShading)->setChecked(true);
}

QDockWidget* MainWindow::addPanel(const QString& title, const QString& name, QWidget* w,
                                  Qt::DockWidgetArea area) {
    auto* dock = new QDockWidget(title, this);
    dock->setObjectName(name);
    dock->setWidget(w);
    addDockWidget(area, dock);
    return dock;
}

void MainWindow::buildDocks() {
    histogram_ = new HistogramPanel;
    histogram_->setObjectName("histogramPanel");
    frames_ = new ImagePanel(tr("Camera frames of the current sequence"));
    up_ = new ImagePanel(tr("Decoded up (projector columns)"));
    vp_ = new ImagePanel(tr("Decoded vp (projector rows)"));
    shading_ = new ImagePanel(tr("Shading"));
    frames_->setObjectName("framesPanel");
    up_->setObjectName("upPanel");
    vp_->setObjectName("vpPanel");
    shading_->setObjectName("shadingPanel");

    QDockWidget* h =
        addPanel(tr("Histogram"), "dockHistogram", histogram_, Qt::RightDockWidgetArea);
    QDockWidget* f = addPanel(tr("Camera frames"), "dockFrames", frames_, Qt::RightDockWidgetArea);
    QDockWidget* u = addPanel(tr("Decoded up"), "dockUp", up_, Qt::RightDockWidgetArea);
    QDockWidget* v = addPanel(tr("Decoded vp"), "dockVp", vp_, Qt::RightDockWidgetArea);
    QDockWidget* s = addPanel(tr("Shading"), "dockShading", shading_, Qt::RightDockWidgetArea);
    QDockWidget* l = addPanel(tr("Log"), "dockLog", log_, Qt::BottomDockWidgetArea);
    tabifyDockWidget(u, v);
    tabifyDockWidget(v, s);
    u->raise();
    (void)h;
    (void)f;
    (void)l;
}

void MainWindow::buildMenus() {
    QMenu* app = menuBar()->addMenu(tr("&SLStudio"));
    app->addAction(action("actionPreferences"));
    app->addAction(action("actionAbout"));
    app->addSeparator();
    app->addAction(action("actionQuit"));

    QMenu* scan = menuBar()->addMenu(tr("S&can"));
    for (const char* n : {"actionStart", "actionStop", "actionSingleScan"})
        scan->addAction(action(n));
    scan->addSeparator();
    for (const char* n :
         {"actionSavePointCloud", "actionSaveScreenshot", "actionSaveFrameSequence"})
        scan->addAction(action(n));
    scan->addSeparator();
    scan->addAction(action("actionReconstructFolder"));

    QMenu* cal = menuBar()->addMenu(tr("&Calibration"));
    for (const char* n :
         {"actionLoadCalibration", "actionExportCalibration", "actionPerformCalibration"})
        cal->addAction(action(n));

    QMenu* proj = menuBar()->addMenu(tr("&Projector"));
    proj->addAction(action("actionUploadScanPatterns"));
    proj->addAction(action("actionUploadCalibrationPatterns"));

    QMenu* view = menuBar()->addMenu(tr("&View"));
    for (QDockWidget* d : findChildren<QDockWidget*>()) view->addAction(d->toggleViewAction());
    view->addSeparator();
    view->addAction(action("actionUpdatePointClouds"));
    view->addAction(action("actionColorShading"));
    view->addAction(action("actionColorDepth"));
    view->addAction(action("actionResetView"));

    QToolBar* tb = addToolBar(tr("Scan"));
    tb->setObjectName("mainToolBar");
    tb->addAction(action("actionStart"));
    tb->addAction(action("actionStop"));
    tb->addAction(action("actionSingleScan"));
    tb->addSeparator();
    tb->addAction(action("actionSavePointCloud"));
    tb->addAction(action("actionSaveScreenshot"));
    tb->addAction(action("actionPerformCalibration"));
    tb->addSeparator();
    tb->addAction(action("actionResetView"));
}

void MainWindow::updateActions() {
    const bool active = pipeline_->isActive();
    stateLabel_->setText(active ? tr("Scanning") : tr("Idle"));
    action("actionStart")->setEnabled(!active);
    action("actionSingleScan")->setEnabled(!active);
    action("actionStop")->setEnabled(active);
    action("actionReconstructFolder")->setEnabled(!active);
    action("actionPerformCalibration")->setEnabled(!active);
    action("actionPreferences")->setEnabled(!active);
    action("actionLoadCalibration")->setEnabled(!active);
    action("actionSavePointCloud")->setEnabled(lastCloud_ != nullptr);
    action("actionSaveFrameSequence")->setEnabled(pipeline_->latestSequence() != nullptr);
    const bool upload = projectorNeedsUpload_ && !active && !uploading_;
    action("actionUploadScanPatterns")->setEnabled(upload);
    action("actionUploadCalibrationPatterns")->setEnabled(upload);
}

double MainWindow::cloudRate() const {
    if (arrivals_.size() < 2) return 0.0;
    const double span = double(arrivals_.back() - arrivals_.front());
    return span > 0 ? 1000.0 * double(arrivals_.size() - 1) / span : 0.0;
}

void MainWindow::updateStatus() {
    rateLabel_->setText(tr("PCPS: %1").arg(fmt(cloudRate(), 2)));
    if (lastCloud_) {
        const StageTimes& t = lastCloud_->times;
        timesLabel_->setText(
            tr("capture %1 ms | decode %2 ms | triangulate %3 ms | render %4 ms")
                .arg(fmt(t.captureMs), fmt(t.decodeMs), fmt(t.triangulateMs), fmt(lastRenderMs_)));
    }
}

void MainWindow::onCloudReady() {
    CloudPtr cloud = pipeline_->takeCloud();
    if (!cloud) return;
    lastCloud_ = cloud;
    ++cloudsReceived_;
    arrivals_.push_back(clock_.elapsed());
    while (arrivals_.size() > 10) arrivals_.pop_front();
    if (settings_.updateClouds) {
        pendingDisplay_ = cloud;
        if (!displayTimer_.isActive())
            displayTimer_.start(int(std::max<qint64>(0, nextDisplayAt_ - clock_.elapsed())));
    }
    updateStatus();
    if (!action("actionSavePointCloud")->isEnabled()) updateActions();
    emit cloudReceived();
}

void MainWindow::displayPending() {
    CloudPtr cloud = std::move(pendingDisplay_);
    pendingDisplay_.reset();
    if (!cloud || !settings_.updateClouds) return;
    const qint64 t0 = clock_.elapsed();
    view_->setCloud(cloud->display);  // renders synchronously
    const qint64 cost = clock_.elapsed() - t0;
    nextDisplayAt_ = clock_.elapsed() + std::min<qint64>(3 * cost, 2000);
}

void MainWindow::onScanPreview() {
    ScanPreviewPtr p = pipeline_->takeScanPreview();
    if (!p) return;
    histogram_->setHistogram(p->histogram, p->saturatedFraction);
    frames_->setImage(p->frames);
    if (!action("actionSaveFrameSequence")->isEnabled()) updateActions();
}

void MainWindow::onDecodedPreview() {
    DecodedPreviewPtr p = pipeline_->takeDecodedPreview();
    if (!p) return;
    up_->setImage(p->up);
    vp_->setImage(p->vp);
    shading_->setImage(p->shading);
}

void MainWindow::refreshRig() {
    const std::string path = settings_.effectiveCalibrationPath();
    if (path.empty()) return;
    try {
        view_->setRig(CalibrationData::load(path));
    } catch (const std::exception& e) {
        logWarning(std::string("Calibration: ") + e.what());
    }
}

void MainWindow::startWith(AppSettings s) {
    arrivals_.clear();
    QString error;
    if (!pipeline_->start(s, &error)) {
        statusBar()->showMessage(tr("Cannot start: %1").arg(error), 10000);
        QMessageBox::warning(this, tr("Cannot start the scan"), error);
        return;
    }
    view_->setRig(pipeline_->calibration());
    updateActions();
}

void MainWindow::startScan() {
    startWith(settings_);
}

void MainWindow::singleScan() {
    AppSettings s = settings_;
    s.continuous = false;
    startWith(s);
}

void MainWindow::stopScan() {
    pipeline_->stop();
    updateActions();
}

QString MainWindow::choosePath(const QString& caption, const QString& filters, bool save,
                               bool folder, const QString& defaultSuffix) {
    QString path;
    if (pathHook_) {
        path = pathHook_(caption, filters, folder);
    } else if (folder) {
        path = QFileDialog::getExistingDirectory(this, caption, settings_.outputFolder);
    } else if (save) {
        QString selected;
        path =
            QFileDialog::getSaveFileName(this, caption, settings_.outputFolder, filters, &selected);
        // Append the suffix of the chosen filter when the name has none.
        if (!path.isEmpty() && QFileInfo(path).suffix().isEmpty()) {
            const int star = selected.indexOf("*.");
            QString suffix = defaultSuffix;
            if (star >= 0) suffix = selected.mid(star + 2).section(QRegExp("[ )]"), 0, 0);
            if (!suffix.isEmpty()) path += "." + suffix;
        }
    } else {
        path = QFileDialog::getOpenFileName(this, caption, settings_.outputFolder, filters);
    }
    if (!path.isEmpty() && !folder && save && QFileInfo(path).suffix().isEmpty() &&
        !defaultSuffix.isEmpty())
        path += "." + defaultSuffix;
    return path;
}

bool MainWindow::savePointCloud() {
    CloudPtr cloud = lastCloud_;
    if (!cloud) {
        statusBar()->showMessage(tr("No point cloud to save yet"), 5000);
        return false;
    }
    const QString path =
        choosePath(tr("Save point cloud"), tr("PLY point cloud (*.ply);;PCD point cloud (*.pcd)"),
                   true, false, "ply");
    if (path.isEmpty()) return false;
    try {
        QApplication::setOverrideCursor(Qt::WaitCursor);
        writePointCloud(path.toStdString(), cloud->cloud);
        QApplication::restoreOverrideCursor();
        logInfo("Saved point cloud (" + std::to_string(cloud->display->validPoints) +
                " points) to " + path.toStdString());
        statusBar()->showMessage(tr("Saved %1").arg(path), 5000);
        return true;
    } catch (const std::exception& e) {
        QApplication::restoreOverrideCursor();
        logError(std::string("Save point cloud: ") + e.what());
        QMessageBox::warning(this, tr("Save point cloud"), QString::fromStdString(e.what()));
        return false;
    }
}

bool MainWindow::saveScreenshot() {
    const QString path =
        choosePath(tr("Save screenshot"), tr("PNG image (*.png)"), true, false, "png");
    if (path.isEmpty()) return false;
    const QImage image = view_->grabImage();
    QSaveFile file(path);  // written to a temporary file, renamed on commit
    if (image.isNull() || !file.open(QIODevice::WriteOnly) || !image.save(&file, "PNG") ||
        !file.commit()) {
        logError("Save screenshot: cannot write " + path.toStdString());
        QMessageBox::warning(this, tr("Save screenshot"), tr("Cannot write %1").arg(path));
        return false;
    }
    logInfo("Saved screenshot to " + path.toStdString());
    return true;
}

bool MainWindow::saveFrameSequence() {
    FramePtr frames = pipeline_->latestSequence();
    if (!frames) {
        statusBar()->showMessage(tr("No frame sequence captured yet"), 5000);
        return false;
    }
    const QString dir = choosePath(tr("Save frame sequence into folder"), QString(), true, true);
    if (dir.isEmpty()) return false;
    try {
        writeFrameSequence(dir.toStdString(), frames->frames);
        logInfo("Saved " + std::to_string(frames->frames.size()) + " frames to " +
                dir.toStdString());
        return true;
    } catch (const std::exception& e) {
        logError(std::string("Save frame sequence: ") + e.what());
        QMessageBox::warning(this, tr("Save frame sequence"), QString::fromStdString(e.what()));
        return false;
    }
}

bool MainWindow::reconstructFromFolder() {
    const QString dir =
        choosePath(tr("Reconstruct the frame sequence in folder"), QString(), false, true);
    if (dir.isEmpty()) return false;
    try {
        FrameSequence frames = readFrameSequence(dir.toStdString());
        // A calibration stored with the frames wins over the configured one.
        const QString local = QDir(dir).filePath("calibration.xml");
        QString error;
        if (!pipeline_->reconstruct(std::move(frames), settings_,
                                    QFileInfo::exists(local) ? local : QString(), &error)) {
            QMessageBox::warning(this, tr("Reconstruct from folder"), error);
            return false;
        }
        view_->setRig(pipeline_->calibration());
        logInfo("Reconstructing " + dir.toStdString() + " with " + settings_.codec);
        updateActions();
        return true;
    } catch (const std::exception& e) {
        logError(std::string("Reconstruct: ") + e.what());
        QMessageBox::warning(this, tr("Reconstruct from folder"), QString::fromStdString(e.what()));
        return false;
    }
}

bool MainWindow::loadCalibration() {
    const QString path =
        choosePath(tr("Load calibration"), tr("Calibration (*.xml)"), false, false);
    if (path.isEmpty()) return false;
    try {
        const CalibrationData c = CalibrationData::load(path.toStdString());
        settings_.calibrationPath = QFileInfo(path).absoluteFilePath();
        store_->setValue(keys::calibrationPath, settings_.calibrationPath);
        view_->setRig(c);
        logInfo("Calibration: loaded " + path.toStdString());
        return true;
    } catch (const std::exception& e) {
        logError(std::string("Calibration: ") + e.what());
        QMessageBox::warning(this, tr("Load calibration"), QString::fromStdString(e.what()));
        return false;
    }
}

bool MainWindow::exportCalibration() {
    const QString path = choosePath(
        tr("Export calibration"),
        tr("SLStudio calibration (*.xml);;Calibration summary (*.slcalib);;MATLAB script (*.m)"),
        true, false, "xml");
    if (path.isEmpty()) return false;
    try {
        const std::string from = settings_.effectiveCalibrationPath();
        if (from.empty()) throw CalibrationError("no calibration loaded");
        CalibrationData::load(from).exportAs(path.toStdString());
        logInfo("Calibration: exported to " + path.toStdString());
        return true;
    } catch (const std::exception& e) {
        logError(std::string("Calibration export: ") + e.what());
        QMessageBox::warning(this, tr("Export calibration"), QString::fromStdString(e.what()));
        return false;
    }
}

void MainWindow::performCalibration() {
    auto* dialog = new CalibrationDialog(this);
    dialog->setAttribute(Qt::WA_DeleteOnClose);
    connect(dialog, &CalibrationDialog::calibrationSaved, this, [this](const QString& path) {
        settings_.calibrationPath = path;
        store_->setValue(keys::calibrationPath, path);
        refreshRig();
        logInfo("Calibration: now using " + path.toStdString());
    });
    dialog->show();
}

PreferencesDialog* MainWindow::createPreferencesDialog() {
    return new PreferencesDialog(settings_, this);
}

void MainWindow::acceptPreferences(const PreferencesDialog& dialog) {
    applySettings(dialog.result());
}

void MainWindow::applySettings(const AppSettings& s) {
    // Whether the projector needs its patterns uploaded is learnt when a scan opens it.
    if (s.projectorBackend != settings_.projectorBackend || s.projectorId != settings_.projectorId)
        projectorNeedsUpload_ = false;
    settings_ = s;
    settings_.save(*store_);
    refreshRig();
    updateActions();
    logInfo("Preferences saved: codec " + s.codec + " (" + toString(s.direction) + "), camera " +
            s.cameraBackend + "/" + s.cameraId + ", projector " + s.projectorBackend + "/" +
            s.projectorId + ", trigger delay " + std::to_string(s.triggerDelayMs) + " ms");
}

void MainWindow::showPreferences() {
    std::unique_ptr<PreferencesDialog> dialog(createPreferencesDialog());
    if (dialog->exec() == QDialog::Accepted) acceptPreferences(*dialog);
}

void MainWindow::uploadPatterns(bool calibrationPatterns) {
    if (pipeline_->isActive() || uploading_) return;
    uploading_ = true;
    updateActions();
    const AppSettings s = settings_;
    const std::string codec = calibrationPatterns ? std::string("Calibration") : s.codec;
    const CodecDir dir = calibrationPatterns ? CodecDir::Both : s.direction;
    QThread* worker = QThread::create([s, codec, dir] {
        try {
            auto projector =
                ProjectorRegistry::instance().create(s.projectorBackend, s.projectorId);
            const cv::Size screen = projector->screenSize();
            auto encoder = CodecRegistry::instance().createEncoder(
                codec, CodecParams{screen.width, screen.height, dir});
            std::vector<cv::Mat> patterns;
            for (int k = 0; k < encoder->numPatterns(); ++k)
                patterns.push_back(encoder->fullPattern(k));
            logInfo("Projector: uploading " + std::to_string(patterns.size()) + " " + codec +
                    " patterns to " + projector->info().label);
            projector->setPatterns(patterns);
            logInfo("Projector: upload finished");
        } catch (const std::exception& e) {
            logError(std::string("Projector upload: ") + e.what());
        }
    });
    connect(worker, &QThread::finished, this, [this, worker] {
        worker->deleteLater();
        uploading_ = false;
        updateActions();
    });
    worker->start();
}

}  // namespace sl::app
