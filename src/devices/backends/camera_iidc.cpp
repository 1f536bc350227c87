// Camera backend "iidc": IIDC (DCAM) cameras on FireWire and USB through libdc1394. The id is
// the camera's 64-bit GUID in hexadecimal, as enumerate() lists it. Frames are Mono8: the
// largest scalable (Format 7) Mono8 mode, else the largest fixed Mono8 mode at its highest
// frame rate; 1394B at 800 Mb/s where the camera supports it. Software trigger uses the IIDC
// 1.31 software trigger (one exposure per getFrame); hardware trigger is external trigger
// mode 0 on source 0. Compiled only when libdc1394 is found.
#include <dc1394/dc1394.h>

#include <cinttypes>
#include <cstdio>
#include <mutex>
#include <thread>

#include "devices/camera.h"

namespace sl {
namespace {

// One libdc1394 context for the process (it owns the bus handles); null when no bus layer
// could be opened (no FireWire stack, no USB access).
dc1394_t* context() {
    static dc1394_t* ctx = dc1394_new();
    return ctx;
}

std::string guidText(uint64_t guid) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%016" PRIx64, guid);
    return buf;
}

std::vector<CameraInfo> enumerateIidc() {
    std::vector<CameraInfo> out;
    dc1394_t* ctx = context();
    if (!ctx) return out;
    dc1394camera_list_t* list = nullptr;
    if (dc1394_camera_enumerate(ctx, &list) != DC1394_SUCCESS || !list) return out;
    for (uint32_t i = 0; i < list->num; ++i) {
        CameraInfo info{"iidc", guidText(list->ids[i].guid), "IIDC", guidText(list->ids[i].guid)};
        if (dc1394camera_t* cam = dc1394_camera_new(ctx, list->ids[i].guid)) {
            if (cam->vendor) info.vendor = cam->vendor;
            if (cam->model) info.model = cam->model;
            dc1394_camera_free(cam);
        }
        out.push_back(info);
    }
    dc1394_camera_free_list(list);
    return out;
}

class CameraIidc : public Camera {
public:
    CameraIidc(const std::string& id, TriggerMode mode) : id_(id), mode_(mode) {
        uint64_t guid = 0;
        char tail = 0;
        if (id.empty() || std::sscanf(id.c_str(), "%" SCNx64 "%c", &guid, &tail) != 1)
            throw DeviceError("IIDC camera '" + id + "': not a GUID (expected hexadecimal, as listed)");
        dc1394_t* ctx = context();
        if (!ctx)
            throw DeviceError("IIDC camera '" + id + "': libdc1394 found no FireWire or USB bus to open");
        camera_ = dc1394_camera_new(ctx, guid);
        if (!camera_) throw DeviceError("IIDC camera '" + id + "': not connected");
        vendor_ = camera_->vendor ? camera_->vendor : "IIDC";
        model_ = camera_->model ? camera_->model : id;
        if (camera_->bmode_capable == DC1394_TRUE &&
            dc1394_video_set_operation_mode(camera_, DC1394_OPERATION_MODE_1394B) == DC1394_SUCCESS)
            check(dc1394_video_set_iso_speed(camera_, DC1394_ISO_SPEED_800), "cannot set ISO speed 800");
        else
            check(dc1394_video_set_iso_speed(camera_, DC1394_ISO_SPEED_400), "cannot set ISO speed 400");
        selectMono8Mode();
        applyTrigger();
    }
    ~CameraIidc() override {
        stopCapture();
        if (camera_) dc1394_camera_free(camera_);
    }

    CameraInfo info() const override { return {"iidc", id_, vendor_, model_}; }

    void startCapture() override {
        if (capturing_) return;
        check(dc1394_capture_setup(camera_, 4, DC1394_CAPTURE_FLAGS_DEFAULT), "cannot set up capture");
        if (dc1394_video_set_transmission(camera_, DC1394_ON) != DC1394_SUCCESS) {
            dc1394_capture_stop(camera_);
            throw DeviceError("IIDC camera '" + id_ + "': cannot start transmission");
        }
        capturing_ = true;
    }
    void stopCapture() override {
        if (!capturing_) return;
        dc1394_video_set_transmission(camera_, DC1394_OFF);
        dc1394_capture_stop(camera_);
        capturing_ = false;
    }
    bool isCapturing() const override { return capturing_; }

    TriggerMode triggerMode() const override { return mode_; }
    void setTriggerMode(TriggerMode mode) override {
        mode_ = mode;
        applyTrigger();
    }
    CameraSettings settings() const override { return settings_; }
    void setSettings(const CameraSettings& s) override {
        setAbsolute(DC1394_FEATURE_SHUTTER, static_cast<float>(s.shutterMs / 1000.0), "shutter");
        setAbsolute(DC1394_FEATURE_GAIN, static_cast<float>(s.gain), "gain");
        settings_ = s;
    }
    cv::Size frameSize() const override { return size_; }

    std::optional<CameraFrame> getFrame(std::chrono::milliseconds timeout) override {
        if (!capturing_) throw DeviceError("IIDC camera '" + id_ + "': getFrame before startCapture");
        if (mode_ == TriggerMode::Software)
            check(dc1394_software_trigger_set_power(camera_, DC1394_ON), "software trigger failed (camera lost?)");
        const auto deadline = std::chrono::steady_clock::now() + timeout;
        for (;;) {
            dc1394video_frame_t* frame = nullptr;
            check(dc1394_capture_dequeue(camera_, DC1394_CAPTURE_POLICY_POLL, &frame),
                  "cannot read a frame (camera lost?)");
            if (frame) {
                CameraFrame f;
                const int w = static_cast<int>(frame->size[0]), h = static_cast<int>(frame->size[1]);
                const bool ok = frame->image && w > 0 && h > 0 && frame->image_bytes >= static_cast<uint32_t>(w) * h;
                if (ok) {
                    f.image = cv::Mat(h, w, CV_8U, frame->image, frame->stride ? frame->stride : w).clone();
                    f.timestampMs = static_cast<double>(frame->timestamp) * 1e-3;
                }
                const bool corrupt = dc1394_capture_is_frame_corrupt(camera_, frame) == DC1394_TRUE;
                dc1394_capture_enqueue(camera_, frame);
                if (ok && !corrupt) return f;
                throw DeviceError("IIDC camera '" + id_ + "': incomplete frame (bus overload or camera lost)");
            }
            if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
    }

private:
    void check(dc1394error_t err, const std::string& what) const {
        if (err != DC1394_SUCCESS)
            throw DeviceError("IIDC camera '" + id_ + "': " + what + ": " + dc1394_error_get_string(err));
    }

    void selectMono8Mode() {
        dc1394video_modes_t modes;
        check(dc1394_video_get_supported_modes(camera_, &modes), "cannot list video modes");
        dc1394video_mode_t best = DC1394_VIDEO_MODE_MIN;
        uint32_t bestW = 0, bestH = 0;
        bool bestScalable = false;
        for (uint32_t i = 0; i < modes.num; ++i) {
            const dc1394video_mode_t m = modes.modes[i];
            dc1394color_coding_t coding;
            const bool scalable = dc1394_is_video_mode_scalable(m) == DC1394_TRUE;
            uint32_t w = 0, h = 0;
            if (scalable) {
                if (dc1394_format7_get_max_image_size(camera_, m, &w, &h) != DC1394_SUCCESS) continue;
                dc1394color_codings_t codings;
                if (dc1394_format7_get_color_codings(camera_, m, &codings) != DC1394_SUCCESS) continue;
                bool mono8 = false;
                for (uint32_t c = 0; c < codings.num; ++c) mono8 |= codings.codings[c] == DC1394_COLOR_CODING_MONO8;
                if (!mono8) continue;
            } else {
                if (dc1394_get_color_coding_from_video_mode(camera_, m, &coding) != DC1394_SUCCESS ||
                    coding != DC1394_COLOR_CODING_MONO8)
                    continue;
                if (dc1394_get_image_size_from_video_mode(camera_, m, &w, &h) != DC1394_SUCCESS) continue;
            }
            // Scalable modes first (full sensor), then the largest image.
            const bool better = (scalable && !bestScalable) ||
                                (scalable == bestScalable && uint64_t(w) * h > uint64_t(bestW) * bestH);
            if (bestW == 0 || better) best = m, bestW = w, bestH = h, bestScalable = scalable;
        }
        if (bestW == 0) throw DeviceError("IIDC camera '" + id_ + "': no Mono8 video mode");
        check(dc1394_video_set_mode(camera_, best), "cannot select the Mono8 mode");
        if (bestScalable) {
            check(dc1394_format7_set_roi(camera_, best, DC1394_COLOR_CODING_MONO8, DC1394_USE_MAX_AVAIL, 0, 0,
                                         static_cast<int32_t>(bestW), static_cast<int32_t>(bestH)),
                  "cannot set the Format 7 region");
        } else {
            dc1394framerates_t rates;
            check(dc1394_video_get_supported_framerates(camera_, best, &rates), "cannot list frame rates");
            if (rates.num > 0) check(dc1394_video_set_framerate(camera_, rates.framerates[rates.num - 1]),
                                     "cannot set the frame rate");
        }
        size_ = cv::Size(static_cast<int>(bestW), static_cast<int>(bestH));
    }

    void applyTrigger() {
        if (mode_ == TriggerMode::Software) {
            dc1394_external_trigger_set_power(camera_, DC1394_OFF);
            check(dc1394_external_trigger_set_mode(camera_, DC1394_TRIGGER_MODE_0), "cannot set trigger mode 0");
            check(dc1394_external_trigger_set_source(camera_, DC1394_TRIGGER_SOURCE_SOFTWARE),
                  "no software trigger (IIDC 1.31 needed)");
            check(dc1394_external_trigger_set_power(camera_, DC1394_ON), "cannot enable the trigger");
        } else {
            check(dc1394_external_trigger_set_mode(camera_, DC1394_TRIGGER_MODE_0), "cannot set trigger mode 0");
            check(dc1394_external_trigger_set_source(camera_, DC1394_TRIGGER_SOURCE_0), "cannot select trigger source 0");
            check(dc1394_external_trigger_set_power(camera_, DC1394_ON), "cannot enable the trigger");
        }
    }

    void setAbsolute(dc1394feature_t feature, float value, const char* name) {
        check(dc1394_feature_set_mode(camera_, feature, DC1394_FEATURE_MODE_MANUAL),
              std::string("cannot set the ") + name + " to manual");
        check(dc1394_feature_set_absolute_control(camera_, feature, DC1394_ON),
              std::string("no absolute control of the ") + name);
        check(dc1394_feature_set_absolute_value(camera_, feature, value), std::string("cannot set the ") + name);
    }

    std::string id_, vendor_, model_;
    TriggerMode mode_;
    dc1394camera_t* camera_ = nullptr;
    bool capturing_ = false;
    cv::Size size_;
    CameraSettings settings_;
};

std::unique_ptr<Camera> createIidc(const std::string& id, TriggerMode mode) {
    return std::make_unique<CameraIidc>(id, mode);
}

}  // namespace

SL_REGISTER_CAMERA_BACKEND("iidc", "IIDC / DCAM cameras (FireWire, USB) via libdc1394", enumerateIidc, createIidc);

}  // namespace sl
