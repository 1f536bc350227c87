// The dockable panels: an image view (camera frames, decoded up/vp, shading), the camera
// histogram with its over-exposure warning, and the log, which is a sink of sl::Logger.
#pragma once

#include <QImage>
#include <QLabel>
#include <QPlainTextEdit>
#include <QTimer>
#include <QWidget>
#include <deque>
#include <memory>
#include <mutex>

#include "core/util/log.h"

namespace sl::app {

// Shows one image scaled to the widget with its aspect ratio kept.
class ImagePanel : public QWidget {
    Q_OBJECT
  public:
    explicit ImagePanel(const QString& placeholder, QWidget* parent = nullptr);
    void setImage(const QImage& image);
    const QImage& image() const { return image_; }
    QSize sizeHint() const override { return {320, 240}; }

  protected:
    void paintEvent(QPaintEvent*) override;

  private:
    QImage image_;
    QString placeholder_;
};

class HistogramPanel : public QWidget {
    Q_OBJECT
  public:
    explicit HistogramPanel(QWidget* parent = nullptr);
    // `saturatedFraction`: share of pixels at >= 250 (the warning shows above 0.5 %).
    void setHistogram(const QImage& histogram, double saturatedFraction);
    bool warningShown() const;

  private:
    ImagePanel* image_;
    QLabel* status_;
};

// The log: every sl::Logger record at or above Info, with its timestamp. Records may come
// from any thread; they are queued under a mutex and appended on the GUI thread by a timer,
// so logging never blocks a worker on the GUI.
class LogPanel : public QPlainTextEdit {
    Q_OBJECT
  public:
    explicit LogPanel(QWidget* parent = nullptr);
    ~LogPanel() override;
    // Appends what is waiting now (also done by the timer).
    void flush();

  private:
    struct Queue {
        std::mutex mutex;
        std::deque<std::string> lines;
    };
    std::shared_ptr<Queue> queue_;
    int sinkId_ = 0;
    QTimer timer_;
};

}  // namespace sl::app
