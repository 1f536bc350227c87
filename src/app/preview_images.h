// Conversions from OpenCV images to the QImages the panels show. They run on the worker
// threads so the GUI thread only paints.
#pragma once

#include <QImage>
#include <opencv2/core.hpp>

#include "core/codec/codec.h"

namespace sl::app {

// A deep copy of an 8-bit grey image (CV_8UC1; CV_8UC3 is treated as BGR).
QImage toQImage(const cv::Mat& image);

// The frames of a sequence as thumbnails (each at most `thumbWidth` wide) in a grid.
QImage thumbnailGrid(const FrameSequence& frames, int thumbWidth = 240);

// A histogram of grey values over all frames (every other row and column is enough): 256
// bins, logarithmic height, the top 10 bins (246..255) drawn red as the over-exposure
// warning. `saturatedFraction` receives the share of pixels >= 250.
QImage histogramImage(const FrameSequence& frames, double* saturatedFraction);

// A decoded coordinate map as 8-bit: value * 255 / range where the mask is set, 0 elsewhere,
// scaled down to at most `maxWidth` columns.
QImage coordinateImage(const cv::Mat& map, const cv::Mat& mask, double range, int maxWidth = 640);

// A grey image scaled down to at most `maxWidth` columns.
QImage greyImage(const cv::Mat& image, int maxWidth = 640);

}  // namespace sl::app
