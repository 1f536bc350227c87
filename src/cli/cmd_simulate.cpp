// `slstudio-cli simulate`: renders a codec's frame sequence with the virtual scanner and
// writes it with the rig's calibration and the ground truth.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli/command.h"
#include "core/codec/codec.h"
#include "core/error.h"
#include "core/io/frame_sequence_io.h"
#include "core/sim/virtual_scanner.h"

namespace fs = std::filesystem;

namespace sl::cli {
namespace {

// Ground-truth depth as a colour image for a quick look: near = red, far = blue, black where
// no surface is seen.
cv::Mat depthPreview(const cv::Mat& depth) {
    const cv::Mat valid = depth == depth;  // not NaN
    double lo = 0, hi = 1;
    cv::minMaxLoc(depth, &lo, &hi, nullptr, nullptr, valid);
    cv::Mat grey;
    const double span = std::max(hi - lo, 1e-6);
    depth.convertTo(grey, CV_8U, -255.0 / span, 255.0 * hi / span);
    cv::Mat colour;
    cv::applyColorMap(grey, colour, cv::COLORMAP_TURBO);
    colour.setTo(cv::Scalar::all(0), ~valid);
    return colour;
}

int runSimulate(const Args& args) {
    // A whole calibration set (board poses) instead of one scan: same as simulate-calibration.
    if (args.flag("calibration-set")) return commands().at("simulate-calibration").run(args);
    args.allowOnly({"rig", "scene", "codec", "dir", "out", "seed", "noise"});
    const std::string codec = args.get("codec", "PhaseShift2x3");
    const CodecDir dir = args.getDir();
    const std::string out = args.get("out");
    const std::string noise = args.get("noise", "");
    if (!noise.empty() && noise != "on" && noise != "off")
        throw UsageError{"option --noise expects 'on' or 'off', got '" + noise + "'"};
    const CodecInfo* info = CodecRegistry::instance().find(codec);
    if (!info) throw UsageError{"unknown codec '" + codec + "' (see 'slstudio-cli codecs')"};
    if (!info->supports(dir))
        throw UsageError{"codec '" + codec + "' does not support direction '" + toString(dir) +
                         "'"};

    // Fail before the (slow) geometry pass when the output cannot be written.
    std::error_code ec;
    fs::create_directories(out, ec);
    if (!fs::is_directory(out, ec)) {
        std::cerr << "slstudio-cli simulate: cannot create the output folder '" << out << "'\n";
        return kOutputFailed;
    }
    const auto t0 = std::chrono::steady_clock::now();
    sim::VirtualRig rig =
        args.has("rig") ? sim::VirtualRig::load(args.get("rig")) : sim::VirtualRig::loadDefault();
    if (args.has("seed")) {
        const int seed = args.getInt("seed", 1);
        if (seed < 0) throw UsageError{"option --seed expects a non-negative integer"};
        rig.radiometry.seed = static_cast<std::uint64_t>(seed);
    }
    if (!noise.empty()) rig.radiometry.noise = noise == "on";
    sim::Scene scene =
        args.has("scene") ? sim::Scene::load(args.get("scene")) : sim::Scene::loadDefault();
    const sim::VirtualScanner scanner(std::move(rig), std::move(scene));
    const auto t1 = std::chrono::steady_clock::now();
    const FrameSequence frames = scanner.renderSequence(codec, dir);
    const auto t2 = std::chrono::steady_clock::now();

    try {
        writeFrameSequence(out, frames);
        scanner.rig().save(out);  // calibration.xml + rig.yml
        scanner.groundTruth().save(out);
        const std::string preview = (fs::path(out) / "depth_preview.png").string();
        if (!cv::imwrite(preview, depthPreview(scanner.groundTruth().depth)))
            throw Error("cannot write " + preview);
    } catch (const Error& e) {
        std::cerr << "slstudio-cli simulate: " << e.what() << "\n";
        return kOutputFailed;
    }
    const double setupMs = std::chrono::duration<double, std::milli>(t1 - t0).count();
    const double renderMs = std::chrono::duration<double, std::milli>(t2 - t1).count();
    std::cout << "codec: " << codec << " (" << toString(dir) << "), " << frames.size() << " frames "
              << scanner.cameraSize().width << "x" << scanner.cameraSize().height << "\n"
              << "noise: " << (scanner.rig().radiometry.noise ? "on" : "off")
              << ", seed: " << scanner.rig().radiometry.seed << "\n"
              << "ground-truth valid pixels: " << scanner.groundTruth().countValid() << "\n"
              << "setup: " << static_cast<int>(setupMs)
              << " ms, render: " << renderMs / frames.size() << " ms/frame\n"
              << "written to " << out << "\n";
    return kOk;
}

}  // namespace

SL_CLI_COMMAND(Command{
    "simulate",
    "render a codec's frames with the virtual scanner, plus ground truth",
    "usage: slstudio-cli simulate --out DIR [--rig R] [--scene S] [--codec C] [--dir h|v|both]\n"
    "                             [--seed N] [--noise on|off]\n\n"
    "Renders the frame sequence of codec C (default PhaseShift2x3, direction h) as the virtual\n"
    "camera sees it while the virtual projector shows each pattern, and writes into DIR:\n"
    "  frameSeq_XX.bmp           the frames (8-bit grey)\n"
    "  calibration.xml, rig.yml  the rig (geometry and radiometry)\n"
    "  xyz.tiff                  ground-truth points, 32-bit float x3, mm, camera frame\n"
    "  depth.tiff, up.tiff, vp.tiff  ground-truth depth (mm) and projector coordinates\n"
    "  mask.png, shadow.png      pixels seen and lit / seen but not lit by the projector\n"
    "  depth_preview.png         the true depth as a colour image (near red, far blue)\n\n"
    "  --rig R      rig .yml (naming its calibration.xml) or a folder with calibration.xml\n"
    "               [+ rig.yml]; default: the shipped default rig\n"
    "  --scene S    scene .yml; default: the shipped default scene\n"
    "  --seed N     noise seed (default: the rig's)\n"
    "  --noise on|off  shot and read noise (quantisation always applies)\n\n"
    "With --calibration-set it renders a calibration set instead (board poses, 12 Calibration\n"
    "frames each; options as 'slstudio-cli simulate-calibration --help').\n\n"
    "Exit codes: 0 ok, 2 bad command line, 3 unreadable rig/scene, 4 output not writable.\n",
    {"calibration-set", "no-noise", "no-background"},
    runSimulate});

}  // namespace sl::cli
