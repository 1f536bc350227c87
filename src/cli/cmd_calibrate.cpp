// `slstudio-cli calibrate`: projector-camera calibration from captured Calibration-codec
// sequences (either folder layout), printing the report and writing calibration.xml.
#include <filesystem>
#include <fstream>
#include <iostream>

#include <opencv2/imgcodecs.hpp>

#include "cli/command.h"
#include "core/calibration/calibrator.h"
#include "core/error.h"
#include "core/io/frame_sequence_io.h"

namespace sl::cli {
namespace {

const char* kCalibrateUsage =
    "usage: slstudio-cli calibrate --frames DIR [DIR...] --rows R --cols C --size MM\n"
    "                              --screen WxH --out calibration.xml [options]\n\n"
    "Calibrates camera and projector from 12-frame Calibration-codec sequences (both\n"
    "directions). Each DIR is a sequence folder (frameSeq_XX.* or patternFrames_*.png) or a\n"
    "folder of sequence folders (calseqN/, seq_*/).\n\n"
    "  --target T          checkerboard (default), circles or acircles\n"
    "  --rows R --cols C   inner corners (checkerboard) or circles per column / row\n"
    "  --size MM           square size or circle spacing (acircles: row distance)\n"
    "  --screen WxH        projector pattern space, e.g. 1824x1140\n"
    "  --out FILE          calibration.xml to write\n"
    "  --export FILE...    also export .slcalib and/or .m\n"
    "  --report FILE       also write the report to FILE\n"
    "  --residuals DIR     write per-view residual images (calib-residuals-<view>.png)\n"
    "  --magnify K         residual arrow magnification (default 10)\n"
    "  --method M          homography (default) or rbf\n"
    "  --robust F          lmeds (default), ransac or lsq (homography method)\n"
    "  --radius PX         window radius around each corner (default 10)\n"
    "  --ransac-threshold PX  RANSAC inlier distance in projector px (default 2)\n"
    "  --camera-flags F    OpenCV flags, e.g. fix_aspect_ratio,fix_principal_point,fix_k2,\n"
    "                      fix_k3,zero_tangent_dist (the default)\n"
    "  --projector-flags F default fix_aspect_ratio,fix_k3\n"
    "  --stereo-flags F    default fix_intrinsic\n"
    "  --no-outlier-rejection  keep every detected view\n"
    "  --no-partial        circle grids: require the complete grid\n"
    "  --min-views N       fewest usable views (default 3)\n";

int runCalibrate(const Args& args) {
    args.allowOnly({"frames", "target", "rows", "cols", "size", "screen", "out", "export",
                    "report", "residuals", "magnify", "method", "robust", "radius", "ransac-threshold",
                    "camera-flags", "projector-flags", "stereo-flags", "no-outlier-rejection",
                    "no-partial", "min-views"});
    CalibratorOptions o;
    try {
        o.target.type = parseTargetType(args.get("target", "checkerboard"));
        o.target.rows = args.getInt("rows", 0);
        o.target.cols = args.getInt("cols", 0);
        o.target.spacing = args.getDouble("size", 0);
        if (!args.has("rows") || !args.has("cols") || !args.has("size"))
            throw UsageError{"--rows, --cols and --size are required"};
        o.target.allowPartial = !args.flag("no-partial");
        o.target.validate();
        const auto [w, h] = parseSize(args.get("screen"), "screen");
        o.screenSize = {w, h};
        o.mapping.method = parseMappingMethod(args.get("method", "homography"));
        o.mapping.robust = parseRobustFit(args.get("robust", "lmeds"));
        o.mapping.windowRadius = args.getDouble("radius", 10.0);
        o.mapping.ransacThreshold = args.getDouble("ransac-threshold", 2.0);
        if (args.has("camera-flags")) o.flags.camera = parseCalibrationFlags(args.get("camera-flags"));
        if (args.has("projector-flags"))
            o.flags.projector = parseCalibrationFlags(args.get("projector-flags"));
        if (args.has("stereo-flags")) o.flags.stereo = parseCalibrationFlags(args.get("stereo-flags"));
        o.rejectOutliers = !args.flag("no-outlier-rejection");
        o.minViews = args.getInt("min-views", 3);
    } catch (const CalibrationError& e) {
        throw UsageError{e.what()};
    }
    const std::string out = args.get("out");
    const auto frameDirs = args.getAll("frames");
    if (frameDirs.empty()) throw UsageError{"missing required option --frames"};
    const double magnify = args.getDouble("magnify", 10.0);

    Calibrator calibrator(o);
    for (const auto& dir : frameDirs) {
        std::vector<std::string> seqs;
        try {
            seqs = listSequenceFolders(dir);
        } catch (const Error&) {
            // Still report it as a failed view so that the others calibrate.
            seqs = {dir};
        }
        if (seqs.empty()) seqs = {dir};
        for (const auto& s : seqs) calibrator.addSequenceFolder(s);
    }
    std::cerr << "calibrating " << calibrator.views().size() << " sequence(s)...\n";
    CalibrationResult result;
    try {
        result = calibrator.calibrate();
    } catch (const CalibrationError& e) {
        std::cerr << "slstudio-cli calibrate: " << e.what() << "\n";
        return kFailure;
    }
    const std::string report = result.report();
    std::cout << report;

    result.data.save(out);
    std::cout << "\nwrote " << out << "\n";
    for (const auto& e : args.getAll("export")) {
        result.data.exportAs(e);
        std::cout << "wrote " << e << "\n";
    }
    if (args.has("report")) {
        const std::string path = args.get("report");
        std::ofstream f(path);
        f << report;
        if (!f) throw CloudIoError("cannot write the report '" + path + "'");
        std::cout << "wrote " << path << "\n";
    }
    if (args.has("residuals")) {
        const std::string dir = args.get("residuals");
        std::error_code ec;
        std::filesystem::create_directories(dir, ec);
        for (size_t i = 0; i < result.views.size(); ++i) {
            const cv::Mat img = result.residualImage(i, magnify);
            if (img.empty()) continue;
            const std::string p = dir + "/calib-residuals-" + result.views[i].name + ".png";
            if (!cv::imwrite(p, img)) throw CloudIoError("cannot write residual image '" + p + "'");
        }
        std::cout << "wrote residual images to " << dir << "\n";
    }
    return kOk;
}

}  // namespace

SL_CLI_COMMAND({"calibrate", "projector-camera calibration from Calibration sequences",
                       kCalibrateUsage, {"no-outlier-rejection", "no-partial"}, runCalibrate});

}  // namespace sl::cli
