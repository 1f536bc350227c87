// The SLStudio main window: the point-cloud view in the centre, dockable panels (histogram,
// camera frames, decoded up and vp, shading, log), the menus and toolbar of the original
// application, and a status bar with the cloud rate and the per-stage times.
#pragma once

#include <QElapsedTimer>
#include <QMainWindow>
#include <QTimer>
#include <deque>
#include <functional>
#include <memory>

#include "app/app_settings.h"
#include "app/payloads.h"

class QAction;
class QLabel;
class QDockWidget;
class QSettings;

namespace sl::app {

class CloudView;
class HistogramPanel;
class ImagePanel;
class LogPanel;
class Pipeline;
class PreferencesDialog;

class MainWindow : public QMainWindow {
    Q_OBJECT
  public:
    explicit MainWindow(QWidget* parent = nullptr);
    ~MainWindow() override;

    // File choosers go through this hook when set (tests; scripted use). It receives the
    // dialog caption, the name filters and whether a folder (not a file) is wanted, and
    // returns the chosen path or an empty string for "cancel".
    using PathHook =
        std::function<QString(const QString& caption, const QString& filters, bool folder)>;
    void setPathHook(PathHook hook) { pathHook_ = std::move(hook); }

    Pipeline* pipeline() const { return pipeline_; }
    CloudView* cloudView() const { return view_; }
    HistogramPanel* histogramPanel() const { return histogram_; }
    LogPanel* logPanel() const { return log_; }
    const AppSettings& settings() const { return settings_; }
    CloudPtr lastCloud() const { return lastCloud_; }
    long cloudsReceived() const { return cloudsReceived_; }
    // Point clouds per second over the last ten clouds (0 before two have arrived).
    double cloudRate() const;
    // An action by object name ("actionStart", "actionSavePointCloud", ...).
    QAction* action(const QString& objectName) const;

    // The Preferences dialog, non-modal for scripting; acceptPreferences() applies and
    // stores what it holds (the menu does both around exec()).
    PreferencesDialog* createPreferencesDialog();
    void acceptPreferences(const PreferencesDialog& dialog);
    void applySettings(const AppSettings& s);

  public slots:
    void startScan();
    void stopScan();
    void singleScan();
    bool savePointCloud();
    bool saveScreenshot();
    bool saveFrameSequence();
    bool reconstructFromFolder();
    bool loadCalibration();
    bool exportCalibration();
    void performCalibration();
    void showPreferences();

  signals:
    void cloudReceived();

  protected:
    void closeEvent(QCloseEvent* e) override;

  private:
    void buildActions();
    void buildDocks();
    void buildMenus();
    void updateActions();
    void onCloudReady();
    void displayPending();
    void onScanPreview();
    void onDecodedPreview();
    void updateStatus();
    void uploadPatterns(bool calibrationPatterns);
    void refreshRig();
    void startWith(AppSettings s);
    QString choosePath(const QString& caption, const QString& filters, bool save, bool folder,
                       const QString& defaultSuffix = QString());
    QDockWidget* addPanel(const QString& title, const QString& name, QWidget* w,
                          Qt::DockWidgetArea area);

    std::unique_ptr<QSettings> store_;
    AppSettings settings_;
    Pipeline* pipeline_ = nullptr;
    CloudView* view_ = nullptr;
    HistogramPanel* histogram_ = nullptr;
    ImagePanel* frames_ = nullptr;
    ImagePanel* up_ = nullptr;
    ImagePanel* vp_ = nullptr;
    ImagePanel* shading_ = nullptr;
    LogPanel* log_ = nullptr;
    QLabel* stateLabel_ = nullptr;
    QLabel* rateLabel_ = nullptr;
    QLabel* timesLabel_ = nullptr;
    PathHook pathHook_;

    CloudPtr lastCloud_;
    long cloudsReceived_ = 0;
    std::deque<qint64> arrivals_;  // ms since clock_ started
    QElapsedTimer clock_;
    double lastRenderMs_ = 0;
    // Display throttle: the newest cloud waits here until the view may draw again. On a
    // software rasteriser drawing competes with the workers for the CPU, so the view keeps
    // its share of the time to about a quarter: after a draw that took t ms the next one
    // starts no earlier than 3 t ms later.
    CloudPtr pendingDisplay_;
    QTimer displayTimer_;
    qint64 nextDisplayAt_ = 0;
    bool projectorNeedsUpload_ = false;
    bool uploading_ = false;
};

}  // namespace sl::app
