// The virtual scanner: renders what the camera of a VirtualRig sees of a Scene while the
// projector shows a given pattern, and knows the ground truth for every camera pixel.
//
// All per-pixel geometry (distorted-lens camera ray on the raw pixel grid, nearest hit,
// projector shadow test, projection into the projector with its distortion, albedo) is
// computed once at construction; each frame is then only "sample the pattern bilinearly,
// shade, add noise, quantise", multithreaded. Frames are a pure function of
// (rig, scene, pattern, seed, frame index).
//
//   auto scanner = sl::sim::VirtualScanner::loadDefault();
//   sl::FrameSequence frames = scanner.renderSequence("PhaseShift2x3", sl::CodecDir::Horizontal);
//   const sl::sim::GroundTruth& gt = scanner.groundTruth();
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "core/codec/codec.h"
#include "core/sim/rig.h"
#include "core/sim/scene.h"

namespace sl::sim {

// Per camera pixel, on the raw (distorted) camera grid.
struct GroundTruth {
    cv::Mat xyz;      // CV_32FC3, camera frame, mm; NaN where the pixel sees no surface
    cv::Mat depth;    // CV_32F, z in mm; NaN where the pixel sees no surface
    cv::Mat up, vp;   // CV_32F, projector column / row of the surface point (pattern pixel
                      // centres at integers); NaN where mask == 0
    cv::Mat mask;     // CV_8U, 255 where a surface is seen AND lit by the projector
    cv::Mat shadow;   // CV_8U, 255 where a surface is seen but NOT lit: occluded from the
                      // projector, facing away from it, or outside its image
    cv::Mat surface;  // CV_32S, index into Scene::surfaces, -1 where nothing is hit

    int countValid() const;

    // Writes xyz.tiff (32FC3), depth.tiff, up.tiff, vp.tiff (32F), mask.png, shadow.png into
    // `dir` (created). Throws SimError.
    void save(const std::string& dir) const;
    // Reads what save() wrote (surface is not stored and comes back empty). Throws SimError
    // naming the missing or malformed file.
    static GroundTruth load(const std::string& dir);
};

class VirtualScanner {
  public:
    VirtualScanner(VirtualRig rig, Scene scene);
    ~VirtualScanner();
    VirtualScanner(VirtualScanner&&) noexcept;
    VirtualScanner& operator=(VirtualScanner&&) noexcept;

    // Rig path as VirtualRig::load, scene path as Scene::load; empty = the shipped default.
    static VirtualScanner load(const std::string& rigPath, const std::string& scenePath);
    static VirtualScanner loadDefault();

    const VirtualRig& rig() const;
    const Scene& scene() const;
    const GroundTruth& groundTruth() const;
    cv::Size cameraSize() const { return rig().cameraSize(); }
    cv::Size projectorSize() const { return rig().projectorSize(); }

    // Changes exposure, noise, response, ambient... without recomputing the geometry.
    void setRadiometry(const RigRadiometry& radiometry);
    void setNoise(bool on);
    void setSeed(std::uint64_t seed);

    // One camera frame (CV_8UC1, camera size) while the projector shows `pattern`: CV_8UC1 or
    // CV_8UC3 (first channel used), full screen, or smaller (1xW, Hx1, 1x1) and tiled to the
    // screen as spec §1.1 says. `frameIndex` selects the noise realisation.
    cv::Mat render(const cv::Mat& pattern, std::uint64_t frameIndex = 0) const;
    // Same with other camera settings (exposure, gain) than the rig's, e.g. from a device.
    cv::Mat render(const cv::Mat& pattern, std::uint64_t frameIndex,
                   const CameraRadiometry& camera) const;
    void render(const cv::Mat& pattern, std::uint64_t frameIndex, const CameraRadiometry& camera,
                cv::Mat& out) const;
    // Projector showing a flat level (0 = black, 255 = white).
    cv::Mat renderFlat(int level, std::uint64_t frameIndex = 0) const;

    // The whole sequence of an encoder; frame k uses noise realisation firstFrameIndex + k.
    FrameSequence renderSequence(const Encoder& encoder, std::uint64_t firstFrameIndex = 0) const;
    // Codec by registry name, built for this rig's projector size. Throws CodecError.
    FrameSequence renderSequence(const std::string& codec, CodecDir dir,
                                 std::uint64_t firstFrameIndex = 0) const;

    // Ground-truth projections of a camera-frame point (mm), with the lens distortions.
    bool cameraPixel(const cv::Vec3d& X, cv::Point2d& pixel) const;
    bool projectorPixel(const cv::Vec3d& X, cv::Point2d& pixel) const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Tiles a (possibly smaller) pattern to `screen` (repeat, then crop top-left; spec §1.1) and
// converts it to CV_8UC1. Throws FrameError for an empty or non-8-bit image.
cv::Mat tilePattern(const cv::Mat& pattern, cv::Size screen);

}  // namespace sl::sim
