#include "app/panels.h"

#include <QFontDatabase>
#include <QPainter>
#include <QVBoxLayout>

namespace sl::app {

ImagePanel::ImagePanel(const QString& placeholder, QWidget* parent)
    : QWidget(parent), placeholder_(placeholder) {
    setMinimumSize(160, 120);
    setAttribute(Qt::WA_OpaquePaintEvent);
}

void ImagePanel::setImage(const QImage& image) {
    image_ = image;
    update();
}

void ImagePanel::paintEvent(QPaintEvent*) {
    QPainter p(this);
    p.fillRect(rect(), QColor(24, 24, 24));
    if (image_.isNull()) {
        p.setPen(QColor(150, 150, 150));
        p.drawText(rect(), Qt::AlignCenter, placeholder_);
        return;
    }
    QSize s = image_.size();
    s.scale(size(), Qt::KeepAspectRatio);
    const QRect target(QPoint((width() - s.width()) / 2, (height() - s.height()) / 2), s);
    p.setRenderHint(QPainter::SmoothPixmapTransform);
    p.drawImage(target, image_);
}

HistogramPanel::HistogramPanel(QWidget* parent) : QWidget(parent) {
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(2, 2, 2, 2);
    image_ = new ImagePanel(tr("Histogram of the camera frames"), this);
    status_ = new QLabel(tr("No frames yet"), this);
    status_->setObjectName("histogramStatus");
    layout->addWidget(image_, 1);
    layout->addWidget(status_);
}

void HistogramPanel::setHistogram(const QImage& histogram, double saturatedFraction) {
    image_->setImage(histogram);
    const QString pct = QString::number(100.0 * saturatedFraction, 'f', 2);
    if (saturatedFraction > 0.005) {
        status_->setText(
            tr("Over-exposed: %1 % of pixels saturated (lower shutter or gain)").arg(pct));
        status_->setStyleSheet("color: #ff4040; font-weight: bold;");
    } else {
        status_->setText(tr("Saturated pixels: %1 %").arg(pct));
        status_->setStyleSheet(QString());
    }
}

bool HistogramPanel::warningShown() const {
    return !status_->styleSheet().isEmpty();
}

LogPanel::LogPanel(QWidget* parent) : QPlainTextEdit(parent), queue_(std::make_shared<Queue>()) {
    setReadOnly(true);
    setMaximumBlockCount(5000);
    setFont(QFontDatabase::systemFont(QFontDatabase::FixedFont));
    setLineWrapMode(QPlainTextEdit::NoWrap);
    std::shared_ptr<Queue> queue = queue_;
    sinkId_ = Logger::instance().addSink(
        [queue](const LogRecord& r) {
            std::lock_guard<std::mutex> lock(queue->mutex);
            queue->lines.push_back(r.format());
            if (queue->lines.size() > 5000) queue->lines.pop_front();
        },
        LogLevel::Info);
    connect(&timer_, &QTimer::timeout, this, &LogPanel::flush);
    timer_.start(100);
}

LogPanel::~LogPanel() {
    Logger::instance().removeSink(sinkId_);
}

void LogPanel::flush() {
    std::deque<std::string> lines;
    {
        std::lock_guard<std::mutex> lock(queue_->mutex);
        lines.swap(queue_->lines);
    }
    for (const std::string& l : lines) appendPlainText(QString::fromStdString(l));
}

}  // namespace sl::app
