#include "app/preview_images.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace sl::app {

namespace {
cv::Mat shrink(const cv::Mat& image, int maxWidth) {
    if (image.cols <= maxWidth || maxWidth <= 0) return image;
    const double s = double(maxWidth) / image.cols;
    cv::Mat out;
    cv::resize(image, out, cv::Size(), s, s, cv::INTER_AREA);
    return out;
}
}  // namespace

QImage toQImage(const cv::Mat& image) {
    if (image.empty()) return {};
    if (image.type() == CV_8UC1) {
        QImage q(image.data, image.cols, image.rows, static_cast<int>(image.step),
                 QImage::Format_Grayscale8);
        return q.copy();
    }
    if (image.type() == CV_8UC3) {
        cv::Mat rgb;
        cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
        QImage q(rgb.data, rgb.cols, rgb.rows, static_cast<int>(rgb.step), QImage::Format_RGB888);
        return q.copy();
    }
    cv::Mat grey;
    image.convertTo(grey, CV_8U);
    return toQImage(grey);
}

QImage thumbnailGrid(const FrameSequence& frames, int thumbWidth) {
    if (frames.empty() || frames[0].empty()) return {};
    const int n = static_cast<int>(frames.size());
    const int cols = std::min(n, n <= 4 ? n : (n <= 9 ? 3 : 4));
    const int rows = (n + cols - 1) / cols;
    const double s = std::min(1.0, double(thumbWidth) / frames[0].cols);
    const int tw = std::max(1, int(std::lround(frames[0].cols * s)));
    const int th = std::max(1, int(std::lround(frames[0].rows * s)));
    const int gap = 2;
    cv::Mat grid(rows * th + (rows - 1) * gap, cols * tw + (cols - 1) * gap, CV_8UC1,
                 cv::Scalar(40));
    for (int i = 0; i < n; ++i) {
        if (frames[i].empty()) continue;
        cv::Mat roi = grid(cv::Rect((i % cols) * (tw + gap), (i / cols) * (th + gap), tw, th));
        cv::resize(frames[i], roi, roi.size(), 0, 0, cv::INTER_AREA);
    }
    return toQImage(grid);
}

QImage histogramImage(const FrameSequence& frames, double* saturatedFraction) {
    double counts[256] = {};
    double total = 0, saturated = 0;
    for (const cv::Mat& f : frames) {
        if (f.empty() || f.type() != CV_8UC1) continue;
        for (int y = 0; y < f.rows; y += 2) {
            const unsigned char* p = f.ptr<unsigned char>(y);
            for (int x = 0; x < f.cols; x += 2) counts[p[x]] += 1;
        }
    }
    for (int v = 0; v < 256; ++v) {
        total += counts[v];
        if (v >= 250) saturated += counts[v];
    }
    if (saturatedFraction) *saturatedFraction = total > 0 ? saturated / total : 0.0;

    const int W = 512, H = 200;
    QImage img(W, H, QImage::Format_RGB32);
    img.fill(qRgb(0, 0, 0));
    double peak = 0;
    for (double c : counts) peak = std::max(peak, std::log1p(c));
    if (peak <= 0) return img;
    for (int v = 0; v < 256; ++v) {
        const int h = int(std::lround(std::log1p(counts[v]) / peak * (H - 4)));
        const QRgb colour = v >= 246 ? qRgb(230, 30, 30) : qRgb(235, 235, 235);
        for (int y = H - h; y < H; ++y) {
            QRgb* line = reinterpret_cast<QRgb*>(img.scanLine(y));
            line[2 * v] = colour;
            line[2 * v + 1] = colour;
        }
    }
    return img;
}

QImage coordinateImage(const cv::Mat& map, const cv::Mat& mask, double range, int maxWidth) {
    if (map.empty() || range <= 0) return {};
    cv::Mat u8;
    map.convertTo(u8, CV_8U, 255.0 / range);
    if (!mask.empty() && mask.size() == map.size()) {
        cv::Mat invalid;
        cv::compare(mask, 0, invalid, cv::CMP_EQ);
        u8.setTo(0, invalid);
    }
    return toQImage(shrink(u8, maxWidth));
}

QImage greyImage(const cv::Mat& image, int maxWidth) {
    if (image.empty()) return {};
    return toQImage(shrink(image, maxWidth));
}

}  // namespace sl::app
