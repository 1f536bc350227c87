#include "app/cloud_view.h"

#include <QVTKOpenGLNativeWidget.h>
#include <vtkActor.h>
#include <vtkAxesActor.h>
#include <vtkBillboardTextActor3D.h>
#include <vtkCamera.h>
#include <vtkCaptionActor2D.h>
#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkIdTypeArray.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkLookupTable.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>

#include <QOpenGLContext>
#include <QOpenGLFunctions>
#include <QSurfaceFormat>
#include <QVBoxLayout>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numeric>

namespace sl::app {

void configureSurfaceFormat() {
    QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
}

namespace {

// The VTK widget, with hooks for context creation (to learn the renderer) and for timing
// each paint.
class RenderWidget : public QVTKOpenGLNativeWidget {
  public:
    using QVTKOpenGLNativeWidget::QVTKOpenGLNativeWidget;
    std::function<void()> onInitialized;
    std::function<void(double)> onPainted;

  protected:
    void initializeGL() override {
        QVTKOpenGLNativeWidget::initializeGL();
        if (onInitialized) onInitialized();
    }
    void paintGL() override {
        const auto t0 = std::chrono::steady_clock::now();
        QVTKOpenGLNativeWidget::paintGL();
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
        if (onPainted) onPainted(ms);
    }
};

vtkSmartPointer<vtkAxesActor> makeAxes(const char* name, double length, bool labels) {
    auto axes = vtkSmartPointer<vtkAxesActor>::New();
    axes->SetTotalLength(length, length, length);
    axes->SetShaftTypeToCylinder();
    axes->SetCylinderRadius(0.02);
    axes->SetConeRadius(0.3);
    if (labels) {
        (void)name;
        axes->SetXAxisLabelText("x");
        axes->SetYAxisLabelText("y");
        axes->SetZAxisLabelText("z");
        for (vtkCaptionActor2D* c : {axes->GetXAxisCaptionActor2D(), axes->GetYAxisCaptionActor2D(),
                                     axes->GetZAxisCaptionActor2D()}) {
            c->GetTextActor()->SetTextScaleModeToNone();
            c->GetCaptionTextProperty()->SetFontSize(13);
            c->GetCaptionTextProperty()->ShadowOff();
            c->GetCaptionTextProperty()->BoldOff();
            c->GetCaptionTextProperty()->ItalicOff();
        }
    } else {
        axes->AxisLabelsOff();
    }
    return axes;
}

}  // namespace

struct CloudView::Impl {
    RenderWidget* widget = nullptr;
    vtkNew<vtkGenericOpenGLRenderWindow> window;
    vtkNew<vtkRenderer> renderer;
    vtkNew<vtkPolyData> polyData;
    vtkNew<vtkPolyDataMapper> mapper;
    vtkNew<vtkActor> actor;
    vtkNew<vtkLookupTable> depthLut;
    vtkNew<vtkTextActor> caption;
    vtkSmartPointer<vtkAxesActor> cameraAxes, projectorAxes;
    vtkNew<vtkBillboardTextActor3D> cameraLabel, projectorLabel;
    std::shared_ptr<const DisplayCloud> cloud;
    bool colorByDepth = false;
    bool viewFitted = false;
    bool cloudPending = false;
    QString rendererName;
    bool software = false;
    double lastRenderMs = 0;
    double setupMs = 0;  // building the VTK arrays and rendering, before the paint
    double projectorOrigin[3] = {0, 0, 0};

    void applyColouring() {
        if (!cloud || cloud->size() == 0) return;
        mapper->ScalarVisibilityOn();
        mapper->SetScalarModeToUsePointFieldData();
        if (colorByDepth) {
            mapper->SelectColorArray("depth");
            mapper->SetColorModeToMapScalars();
            mapper->SetLookupTable(depthLut);
            const double lo = cloud->zMin, hi = std::max(cloud->zMax, cloud->zMin + 1e-3f);
            mapper->SetScalarRange(lo, hi);
            depthLut->SetRange(lo, hi);
        } else {
            mapper->SelectColorArray("shading");
            mapper->SetColorModeToDirectScalars();
        }
    }

    void updateCaption() {
        if (!cloud) {
            caption->SetInput("No point cloud yet: Scan > Start");
            return;
        }
        char text[160];
        std::snprintf(text, sizeof text, "%d points (%zu shown), z %.0f-%.0f mm, colour: %s",
                      cloud->validPoints, cloud->size(), cloud->zMin, cloud->zMax,
                      colorByDepth ? "depth" : "shading");
        caption->SetInput(text);
    }
};

CloudView::CloudView(QWidget* parent) : QWidget(parent), impl_(std::make_unique<Impl>()) {
    Impl& d = *impl_;
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(0, 0, 0, 0);
    d.widget = new RenderWidget(this);
    d.widget->setObjectName("cloudRenderWidget");
    layout->addWidget(d.widget);
    d.widget->setRenderWindow(d.window);
    d.window->AddRenderer(d.renderer);
    d.renderer->SetBackground(0, 0, 0);

    vtkNew<vtkInteractorStyleTrackballCamera> style;
    d.window->GetInteractor()->SetInteractorStyle(style);

    d.mapper->SetInputData(d.polyData);
    d.actor->SetMapper(d.mapper);
    d.actor->GetProperty()->SetPointSize(2);
    d.actor->GetProperty()->LightingOff();
    d.renderer->AddActor(d.actor);

    d.depthLut->SetHueRange(0.667, 0.0);  // near blue .. far red
    d.depthLut->SetSaturationRange(1, 1);
    d.depthLut->SetValueRange(1, 1);
    d.depthLut->Build();

    d.cameraAxes = makeAxes("cam", 50.0, true);
    d.projectorAxes = makeAxes("proj", 50.0, true);
    d.renderer->AddActor(d.cameraAxes);
    d.renderer->AddActor(d.projectorAxes);
    d.projectorAxes->VisibilityOff();
    for (vtkBillboardTextActor3D* label : {d.cameraLabel.Get(), d.projectorLabel.Get()}) {
        label->GetTextProperty()->SetFontSize(14);
        label->GetTextProperty()->SetColor(1.0, 0.85, 0.3);
        label->GetTextProperty()->SetJustificationToCentered();
        d.renderer->AddActor(label);
    }
    d.cameraLabel->SetInput("camera");
    d.cameraLabel->SetPosition(0, -12, 0);
    d.projectorLabel->SetInput("projector");
    d.projectorLabel->VisibilityOff();

    d.caption->GetTextProperty()->SetFontSize(14);
    d.caption->GetTextProperty()->SetColor(0.85, 0.85, 0.85);
    d.caption->SetDisplayPosition(10, 10);
    d.renderer->AddViewProp(d.caption);
    d.updateCaption();

    d.widget->onInitialized = [this] {
        Impl& d = *impl_;
        QOpenGLContext* ctx = QOpenGLContext::currentContext();
        if (ctx) {
            const auto* name =
                reinterpret_cast<const char*>(ctx->functions()->glGetString(GL_RENDERER));
            d.rendererName = name ? QString::fromLatin1(name) : QString();
            const QString lower = d.rendererName.toLower();
            d.software = lower.contains("llvmpipe") || lower.contains("softpipe") ||
                         lower.contains("swrast") || lower.contains("software");
            emit rendererKnown(d.rendererName, d.software);
        }
    };
    d.widget->onPainted = [this](double ms) {
        Impl& d = *impl_;
        if (d.cloudPending) {
            d.cloudPending = false;
            d.lastRenderMs = d.setupMs + ms;
            emit cloudDisplayed(d.lastRenderMs);
        }
    };
    resetView();
}

CloudView::~CloudView() = default;

void CloudView::setCloud(std::shared_ptr<const DisplayCloud> cloud) {
    Impl& d = *impl_;
    const auto t0 = std::chrono::steady_clock::now();
    d.cloud = std::move(cloud);
    const vtkIdType n = d.cloud ? static_cast<vtkIdType>(d.cloud->size()) : 0;

    vtkNew<vtkFloatArray> coords;
    coords->SetNumberOfComponents(3);
    coords->SetNumberOfTuples(n);
    vtkNew<vtkUnsignedCharArray> shading;
    shading->SetName("shading");
    shading->SetNumberOfComponents(3);
    shading->SetNumberOfTuples(n);
    vtkNew<vtkFloatArray> depth;
    depth->SetName("depth");
    depth->SetNumberOfTuples(n);
    vtkNew<vtkIdTypeArray> offsets, connectivity;
    offsets->SetNumberOfTuples(n + 1);
    connectivity->SetNumberOfTuples(n);
    if (n > 0) {
        std::copy(d.cloud->xyz.begin(), d.cloud->xyz.end(), coords->GetPointer(0));
        unsigned char* rgb = shading->GetPointer(0);
        float* z = depth->GetPointer(0);
        for (vtkIdType i = 0; i < n; ++i) {
            const unsigned char g = d.cloud->shading[i];
            rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = g;
            z[i] = d.cloud->xyz[3 * i + 2];
        }
        std::iota(connectivity->GetPointer(0), connectivity->GetPointer(0) + n, vtkIdType(0));
    }
    std::iota(offsets->GetPointer(0), offsets->GetPointer(0) + n + 1, vtkIdType(0));

    vtkNew<vtkPoints> points;
    points->SetData(coords);
    vtkNew<vtkCellArray> verts;
    verts->SetData(offsets, connectivity);
    d.polyData->SetPoints(points);
    d.polyData->SetVerts(verts);
    d.polyData->GetPointData()->Initialize();
    d.polyData->GetPointData()->AddArray(shading);
    d.polyData->GetPointData()->AddArray(depth);
    d.polyData->Modified();
    d.applyColouring();
    d.updateCaption();

    if (!d.viewFitted && n > 0) {
        resetView();  // the first cloud decides the initial view
        d.viewFitted = true;
    } else {
        d.renderer->ResetCameraClippingRange();
    }
    d.cloudPending = true;
    d.window->Render();
    d.setupMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::shared_ptr<const DisplayCloud> CloudView::cloud() const {
    return impl_->cloud;
}

void CloudView::setRig(const CalibrationData& c) {
    Impl& d = *impl_;
    // X_proj = Rp X_cam + Tp, so the projector frame in camera coordinates is
    // R = Rp^T, origin = -Rp^T Tp.
    const cv::Matx33d Rt = c.Rp.t();
    const cv::Vec3d o = -(Rt * c.Tp);
    vtkNew<vtkMatrix4x4> m;
    for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) m->SetElement(r, k, Rt(r, k));
        m->SetElement(r, 3, o[r]);
        d.projectorOrigin[r] = o[r];
    }
    d.projectorAxes->SetUserMatrix(m);
    d.projectorAxes->SetVisibility(cv::norm(c.Tp) > 0 ? 1 : 0);
    d.projectorLabel->SetPosition(o[0], o[1] - 12, o[2]);
    d.projectorLabel->SetVisibility(cv::norm(c.Tp) > 0 ? 1 : 0);
    d.window->Render();
}

void CloudView::setColorByDepth(bool depth) {
    impl_->colorByDepth = depth;
    impl_->applyColouring();
    impl_->updateCaption();
    impl_->window->Render();
}

bool CloudView::colorByDepth() const {
    return impl_->colorByDepth;
}
QString CloudView::renderer() const {
    return impl_->rendererName;
}
bool CloudView::softwareRenderer() const {
    return impl_->software;
}
double CloudView::lastRenderMs() const {
    return impl_->lastRenderMs;
}

QImage CloudView::grabImage() {
    return impl_->widget->grabFramebuffer();
}

void CloudView::resetView() {
    Impl& d = *impl_;
    vtkCamera* cam = d.renderer->GetActiveCamera();
    cam->SetViewUp(0, -1, 0);  // image convention: y down
    cam->SetViewAngle(30.0);
    // What to fit: the cloud when there is one, else both coordinate frames.
    double b[6] = {-60, 60, -60, 60, 0, 60};
    if (d.cloud && d.cloud->size() > 0) {
        d.polyData->GetBounds(b);
    } else {
        for (int i = 0; i < 3; ++i) {
            b[2 * i] = std::min(b[2 * i], d.projectorOrigin[i] - 60);
            b[2 * i + 1] = std::max(b[2 * i + 1], d.projectorOrigin[i] + 60);
        }
    }
    // Look along the camera's optical axis from behind the box's near face, far enough
    // back that its x/y extent fills about 85 % of the view.
    const double cx = 0.5 * (b[0] + b[1]), cy = 0.5 * (b[2] + b[3]), cz = 0.5 * (b[4] + b[5]);
    const double hx = std::max(1.0, 0.5 * (b[1] - b[0])), hy = std::max(1.0, 0.5 * (b[3] - b[2]));
    const double aspect =
        d.widget->height() > 0 ? double(d.widget->width()) / d.widget->height() : 4.0 / 3.0;
    const double t = std::tan(0.5 * 30.0 * M_PI / 180.0);
    const double distance = std::max(hy, hx / aspect) / t / 0.85;
    cam->SetFocalPoint(cx, cy, cz);
    cam->SetPosition(cx, cy, b[4] - distance);
    d.renderer->ResetCameraClippingRange();
    d.window->Render();
}

}  // namespace sl::app
