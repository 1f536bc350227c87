// The central 3-D view: the current point cloud (coloured by shading or by depth), the
// camera and projector coordinate frames, mouse navigation and a "reset view". It is the one
// unit of the application that includes VTK (an OpenGL VTK widget inside a plain QWidget).
#pragma once

#include <QImage>
#include <QWidget>
#include <memory>

#include "app/payloads.h"
#include "core/calibration/calibration_data.h"

namespace sl::app {

// Must run before the QApplication is constructed: VTK needs its OpenGL surface format as
// the application default.
void configureSurfaceFormat();

class CloudView : public QWidget {
    Q_OBJECT
  public:
    explicit CloudView(QWidget* parent = nullptr);
    ~CloudView() override;

    // Shows `cloud` (the decimated display copy) at the next repaint.
    void setCloud(std::shared_ptr<const DisplayCloud> cloud);
    std::shared_ptr<const DisplayCloud> cloud() const;
    // Draws the camera frame at the origin and the projector frame at [Rp|Tp]^-1.
    void setRig(const CalibrationData& calibration);
    void setColorByDepth(bool depth);
    bool colorByDepth() const;

    // The OpenGL renderer string once the context exists, and whether it is a software
    // rasteriser (llvmpipe, softpipe, swrast): the display then draws fewer points.
    QString renderer() const;
    bool softwareRenderer() const;

    // Renders now and returns the framebuffer (what "Save screenshot" writes).
    QImage grabImage();
    // Last render time in milliseconds.
    double lastRenderMs() const;

  public slots:
    // Looks along the camera's optical axis (+z, y down) and fits the cloud and both frames.
    void resetView();

  signals:
    // After a render that showed a cloud given to setCloud(), with the render time.
    void cloudDisplayed(double renderMs);
    void rendererKnown(QString renderer, bool software);

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace sl::app
