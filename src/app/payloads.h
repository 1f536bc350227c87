// What the pipeline stages hand each other and the GUI. Payloads are immutable once made
// and travel as std::shared_ptr<const T>, so no stage ever copies pixels or shares a
// mutable buffer with another thread.
#pragma once

#include <QImage>
#include <QMetaType>
#include <memory>
#include <vector>

#include "core/codec/codec.h"
#include "core/triangulation/triangulator.h"

namespace sl::app {

struct StageTimes {
    double captureMs = 0;      // one full sequence: display + trigger + exposure, all frames
    double decodeMs = 0;       // decoder only
    double triangulateMs = 0;  // triangulation only
};

struct FramePayload {
    FrameSequence frames;
    long sequence = 0;  // counts from 1 per scan
    StageTimes times;
};

struct DecodedPayload {
    DecodedMaps maps;
    long sequence = 0;
    StageTimes times;
};

// A decimated copy of a cloud for drawing: packed xyz (mm) and grey shading per point.
struct DisplayCloud {
    std::vector<float> xyz;
    std::vector<unsigned char> shading;
    float zMin = 0, zMax = 0;
    int validPoints = 0;  // finite points of the full cloud
    size_t size() const { return shading.size(); }
};

struct CloudPayload {
    PointCloud cloud;  // the full organised cloud: what exports write
    std::shared_ptr<const DisplayCloud> display;
    long sequence = 0;
    StageTimes times;
};

// Images for the panels, made on the worker threads (QImage is safe off the GUI thread).
struct ScanPreview {
    QImage frames;                 // thumbnails of the sequence in a grid
    QImage histogram;              // 256-bin histogram, saturated bins red
    double saturatedFraction = 0;  // pixels at >= 250
    long sequence = 0;
};

struct DecodedPreview {
    QImage up, vp, shading;  // 8-bit; a missing map stays null
    long sequence = 0;
};

using FramePtr = std::shared_ptr<const FramePayload>;
using DecodedPtr = std::shared_ptr<const DecodedPayload>;
using CloudPtr = std::shared_ptr<const CloudPayload>;
using ScanPreviewPtr = std::shared_ptr<const ScanPreview>;
using DecodedPreviewPtr = std::shared_ptr<const DecodedPreview>;

}  // namespace sl::app

Q_DECLARE_METATYPE(sl::app::FramePtr)
Q_DECLARE_METATYPE(sl::app::DecodedPtr)
Q_DECLARE_METATYPE(sl::app::CloudPtr)
