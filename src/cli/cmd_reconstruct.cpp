// `slstudio-cli reconstruct`: decodes a captured frame folder and triangulates a point cloud.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <vector>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli/command.h"
#include "core/calibration/calibration_data.h"
#include "core/codec/codec.h"
#include "core/error.h"
#include "core/io/frame_sequence_io.h"
#include "core/io/point_cloud_io.h"
#include "core/triangulation/triangulator.h"
#include "core/util/simd_dispatch.h"

namespace sl::cli {
namespace {

using Clock = std::chrono::steady_clock;
// Above this share of pixels with a clipped sample the report warns of over-exposure (a few
// specular highlights, as in the example skull capture (0.006 %), stay below it).
constexpr double kOverExposedPct = 1.0;

double msSince(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void writeImage(const std::string& path, const cv::Mat& img, const char* what) {
    bool ok = false;
    try {
        ok = cv::imwrite(path, img);
    } catch (const cv::Exception&) {
    }
    if (!ok) throw CloudIoError(std::string("cannot write the ") + what + " image '" + path + "'");
}

// up/vp as 32-bit float TIFF (exact), or an 8-bit visualisation for other extensions.
void writeCoordinate(const std::string& path, const cv::Mat& coord, const cv::Mat& mask,
                     double extent, const char* what) {
    if (coord.empty()) throw Error(std::string("the decoder produced no ") + what);
    const bool tiff = path.size() > 4 && (path.substr(path.size() - 4) == ".tif" ||
                                          path.substr(path.size() - 5) == ".tiff");
    if (tiff) {
        writeImage(path, coord, what);
        return;
    }
    cv::Mat vis;
    coord.convertTo(vis, CV_8U, 255.0 / extent);
    vis.setTo(0, mask == 0);
    writeImage(path, vis, what);
}

int runReconstruct(const Args& args) {
    args.allowOnly({"codec", "dir", "calibration", "frames", "out", "up", "vp", "mask", "shading",
                    "correct-projector-distortion", "ignore-projector-distortion", "repeat",
                    "threads"});
    if (args.flag("correct-projector-distortion") && args.flag("ignore-projector-distortion"))
        throw UsageError{"--correct-projector-distortion and --ignore-projector-distortion exclude each other"};
    const int repeat = args.getInt("repeat", 1);
    if (repeat < 1 || repeat > 1000) throw UsageError{"option --repeat expects 1..1000"};
    if (args.has("threads")) {
        const int threads = args.getInt("threads", 0);
        if (threads < 1 || threads > 256) throw UsageError{"option --threads expects 1..256"};
        cv::setNumThreads(threads);
    }
    const std::string codec = args.get("codec", "PhaseShift2x3");
    const CodecDir dir = args.getDir();
    const std::string calPath = args.get("calibration");
    const std::string framesDir = args.get("frames");
    const std::string out = args.get("out");
    if (!CodecRegistry::instance().find(codec))
        throw UsageError{"unknown codec '" + codec + "' (see 'slstudio-cli codecs')"};

    const CalibrationData cal = CalibrationData::load(calPath);
    const CodecParams params{cal.screenResX, cal.screenResY, dir};
    auto decoder = CodecRegistry::instance().createDecoder(codec, params);

    auto t0 = Clock::now();
    const FrameSequence frames = readFrameSequence(framesDir);
    const double readMs = msSince(t0);
    try {
        checkFrameSequence(frames, decoder->numPatterns(), cal.frameSize(), framesDir);
    } catch (const FrameError& e) {
        throw FrameError(std::string(e.what()) + " (codec " + codec + ", direction " +
                         toString(dir) + ", calibration '" + calPath + "')");
    }

    // The projector's lens distortion is corrected whenever the calibration has one, as in the
    // application's default: ignoring a kp of −0.02 (the virtual rig's) bends a plane by
    // millimetres. --ignore-projector-distortion gives the original's camera-only triangulation
    // (spec §2.2).
    TriangulatorOptions topt;
    const bool distorted = cv::norm(cal.kp) > 0;
    topt.correctProjectorDistortion = distorted && !args.flag("ignore-projector-distortion");
    t0 = Clock::now();
    const Triangulator triangulator(cal, topt);
    const double setupMs = msSince(t0);

    // The first call pays for page faults and thread start-up; with --repeat the report gives
    // the median of the further calls, the steady state of a scanner.
    DecodedMaps maps;
    PointCloud cloud;
    std::vector<double> decodeTimes, triTimes;
    for (int i = 0; i < repeat; ++i) {
        t0 = Clock::now();
        maps = decoder->decode(frames);
        decodeTimes.push_back(msSince(t0));
        t0 = Clock::now();
        triangulator.triangulate(maps, cloud);
        triTimes.push_back(msSince(t0));
    }
    auto steady = [](std::vector<double> t) {
        if (t.size() > 1) t.erase(t.begin());
        std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
        return t[t.size() / 2];
    };
    const double decodeMs = steady(decodeTimes), triMs = steady(triTimes);
    const std::string timing = repeat > 1 ? ", median of " + std::to_string(repeat - 1) + " after the first" : ", one cold call";

    // Pixels with a clipped sample: the decoders mask them, so an over-exposed capture comes out
    // sparse; say so, with the remedy.
    cv::Mat clipped(frames[0].size(), CV_8U, cv::Scalar(0));
    for (const cv::Mat& f : frames) clipped |= f == 255;
    const double clippedPct = 100.0 * cv::countNonZero(clipped) / clipped.total();
    const bool overExposed = clippedPct > kOverExposedPct;
    if (overExposed)
        std::fprintf(stderr,
                     "slstudio-cli reconstruct: warning: %.1f %% of the pixels of %s read 255 (clipped) in some "
                     "frame; the decoders mask them: lower the camera exposure or gain, or the projector "
                     "brightness\n",
                     clippedPct, framesDir.c_str());
    const int valid = cloud.countValid();
    if (valid == 0) {
        std::cerr << "slstudio-cli reconstruct: no valid points (mask empty)"
                  << (overExposed ? ", the frames are over-exposed (see above)" : "") << "; nothing written\n";
        return kFailure;
    }
    if (args.has("up")) writeCoordinate(args.get("up"), maps.up, maps.mask, cal.screenResX, "up");
    if (args.has("vp")) writeCoordinate(args.get("vp"), maps.vp, maps.mask, cal.screenResY, "vp");
    if (args.has("mask")) writeImage(args.get("mask"), maps.mask, "mask");
    if (args.has("shading")) writeImage(args.get("shading"), maps.shading, "shading");
    t0 = Clock::now();
    writePointCloud(out, cloud);
    const double writeMs = msSince(t0);

    double zmin = 1e30, zmax = -1e30;
    for (int y = 0; y < cloud.xyz.rows; ++y)
        for (int x = 0; x < cloud.xyz.cols; ++x) {
            const float z = cloud.xyz.at<cv::Vec3f>(y, x)[2];
            if (z == z) {
                zmin = std::min<double>(zmin, z);
                zmax = std::max<double>(zmax, z);
            }
        }
    std::printf("frames:        %zu x %dx%d from %s (read %.1f ms)\n", frames.size(),
                frames[0].cols, frames[0].rows, framesDir.c_str(), readMs);
    std::printf("clipped:       %.1f %% of the pixels (a 255 in some frame; masked)\n", clippedPct);
    std::printf("codec:         %s, direction %s, projector %dx%d\n", codec.c_str(),
                toString(dir).c_str(), cal.screenResX, cal.screenResY);
    std::printf("valid points:  %d of %d (%.1f %%)\n", valid, cloud.xyz.rows * cloud.xyz.cols,
                100.0 * valid / (cloud.xyz.rows * cloud.xyz.cols));
    std::printf("depth range:   %.1f .. %.1f mm\n", zmin, zmax);
    std::printf("decode:        %.2f ms (%d thread%s, %s kernels%s)\n", decodeMs, cv::getNumThreads(),
                cv::getNumThreads() == 1 ? "" : "s",
                simd::levelName(simd::maxLevel()), timing.c_str());
    std::printf("triangulate:   %.2f ms (ray table %.0f ms, once per calibration), projector distortion %s\n",
                triMs, setupMs,
                !distorted ? "none in the calibration" : topt.correctProjectorDistortion ? "corrected" : "ignored");
    std::printf("wrote:         %s (%.0f ms)\n", out.c_str(), writeMs);
    return kOk;
}

SL_CLI_COMMAND({"reconstruct", "decode a frame folder and triangulate a point cloud",
                "usage: slstudio-cli reconstruct --calibration FILE --frames DIR --out FILE.ply|.pcd\n"
                "                                [--codec C] [--dir h|v|both] [--up FILE] [--vp FILE]\n"
                "                                [--mask FILE] [--shading FILE]\n"
                "                                [--ignore-projector-distortion] [--repeat N] [--threads N]\n\n"
                "  --codec C         codec the frames were captured with (default PhaseShift2x3)\n"
                "  --dir D           h (default), v or both\n"
                "  --calibration F   calibration.xml (its screenResX/Y define the pattern space)\n"
                "  --frames DIR      folder with frameSeq_XX.* or patternFrames_XX.* frames\n"
                "  --out FILE        .ply (binary, valid points) or .pcd (binary, organised)\n"
                "  --up/--vp FILE    decoded coordinates: .tif = 32-bit float, else 8-bit image\n"
                "  --mask/--shading FILE   8-bit images of the mask and the shading\n"
                "  --ignore-projector-distortion    triangulate without the calibration's kp, as the\n"
                "                    original did (kp is used by default when it is non-zero;\n"
                "                    --correct-projector-distortion is accepted and is the default)\n"
                "  --repeat N        decode and triangulate N times; times are the median after the\n"
                "                    first (cold) call\n"
                "  --threads N       worker threads (default: all cores)\n\n"
                "Exit codes: 0 ok, 1 no valid points, 2 usage, 3 bad input, 4 output failed.\n",
                {"correct-projector-distortion", "ignore-projector-distortion"}, runReconstruct});

}  // namespace
}  // namespace sl::cli
