// `slstudio-cli accuracy`: renders every registered codec's sequence with the virtual scanner
// (realistic noise), decodes, triangulates and compares with the ground truth; writes the
// table as Markdown (docs/accuracy.md). New codecs appear in the table automatically.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <opencv2/core/utility.hpp>
#include <sstream>
#include <thread>

#include "cli/command.h"
#include "core/codec/codec.h"
#include "core/error.h"
#include "core/io/point_cloud_io.h"  // writeFileAtomically
#include "core/sim/evaluation.h"
#include "core/sim/virtual_scanner.h"
#include "core/triangulation/triangulator.h"

namespace fs = std::filesystem;

namespace sl::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct Row {
    std::string codec, dir;
    int frames = 0;
    sim::DepthErrorStats stats;
    double decodeMs = 0;
    std::string error;
};

std::vector<Row> runScene(const sim::VirtualScanner& scanner, const std::vector<CodecDir>& dirs,
                          int repeat, const std::string& only) {
    TriangulatorOptions topt;
    const auto& kp = scanner.rig().calibration.kp;
    topt.correctProjectorDistortion = cv::norm(cv::Mat(kp)) > 0;
    const Triangulator triangulator(scanner.rig().calibration, topt);
    const CodecParams base{scanner.projectorSize().width, scanner.projectorSize().height,
                           CodecDir::Horizontal};
    std::vector<Row> rows;
    for (const std::string& name : CodecRegistry::instance().names(false)) {
        if (!only.empty() && name != only) continue;
        const CodecInfo* info = CodecRegistry::instance().find(name);
        for (CodecDir d : dirs) {
            if (!info->supports(d)) continue;
            Row r;
            r.codec = name;
            r.dir = toString(d);
            try {
                CodecParams p = base;
                p.dir = d;
                const auto enc = CodecRegistry::instance().createEncoder(name, p);
                const auto dec = CodecRegistry::instance().createDecoder(name, p);
                const FrameSequence frames = scanner.renderSequence(*enc);
                r.frames = static_cast<int>(frames.size());
                // A first, untimed decode faults the decoder's buffers in; each timed one
                // starts with the previous maps freed, so it reuses their memory as a scanner's
                // steady state does.
                std::vector<double> times;
                DecodedMaps maps = dec->decode(frames);
                for (int i = 0; i < repeat; ++i) {
                    maps = DecodedMaps();
                    const auto t0 = Clock::now();
                    maps = dec->decode(frames);
                    times.push_back(
                        std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
                }
                std::nth_element(times.begin(), times.begin() + times.size() / 2, times.end());
                r.decodeMs = times[times.size() / 2];
                const PointCloud cloud = triangulator.triangulate(maps);
                r.stats = sim::evaluateOrganised(cloud.xyz, scanner.groundTruth());
            } catch (const std::exception& e) {
                r.error = e.what();
            }
            std::cerr << "  " << name << " (" << r.dir << "): "
                      << (r.error.empty() ? "rms " + std::to_string(r.stats.rmsMm) + " mm"
                                          : "error: " + r.error)
                      << "\n";
            rows.push_back(std::move(r));
        }
    }
    return rows;
}

std::string table(const std::vector<Row>& rows) {
    std::ostringstream o;
    o << "| Codec | Dir | Frames | RMS (mm) | RMS ≤1 mm (mm) | P95 (mm) | Completeness (%) | "
         "Outliers >1 mm (%) | Decode (ms) |\n"
      << "|---|---|---:|---:|---:|---:|---:|---:|---:|\n";
    o << std::fixed;
    for (const Row& r : rows) {
        o << "| " << r.codec << " | " << r.dir << " | " << r.frames << " | ";
        if (!r.error.empty()) {
            o << "error: " << r.error << " | | | | | |\n";
            continue;
        }
        if (r.stats.compared == 0) {
            o << "— | — | — | 0.0 | — | " << std::setprecision(1) << r.decodeMs << " |\n";
            continue;
        }
        o << std::setprecision(3) << r.stats.rmsMm << " | " << r.stats.rmsInlierMm << " | "
          << r.stats.p95Mm << " | " << std::setprecision(1) << r.stats.completeness << " | "
          << std::setprecision(2) << r.stats.outlierRate << " | " << std::setprecision(1)
          << r.decodeMs << " |\n";
    }
    return o.str();
}

// Which projector coordinate carries the depth in this rig: the one along the baseline (the
// projector's centre in the camera frame, −Rpᵀ·Tp).
std::string directionsNote(const sim::VirtualRig& rig) {
    const cv::Vec3d c = -(rig.calibration.Rp.t() * rig.calibration.Tp);
    const bool alongX = std::abs(c[0]) >= std::abs(c[1]);
    std::ostringstream o;
    o << "**Directions.** In this rig the projector sits " << (alongX ? "beside" : "above or below")
      << " the camera (baseline " << std::lround(c[0]) << ", " << std::lround(c[1]) << ", " << std::lround(c[2])
      << " mm, mostly along " << (alongX ? "x" : "y") << "), so projector "
      << (alongX ? "rows" : "columns") << " carry little depth information: the "
      << (alongX ? "v" : "h") << " rows show how poorly a " << (alongX ? "row" : "column")
      << "-only code triangulates with such a rig (tiny coordinate errors become large depth errors), "
      << "not a decoder defect. \"both\" intersects the column and the row planes in the "
      << "least-squares sense.\n\n";
    return o.str();
}

int runAccuracy(const Args& args) {
    args.allowOnly({"out", "rig", "scene", "seed", "repeat", "codec"});
    const int repeat = args.getInt("repeat", 3);
    if (repeat < 1 || repeat > 100) throw UsageError{"option --repeat expects 1..100"};
    const std::string only = args.get("codec", "");
    if (!only.empty() && !CodecRegistry::instance().find(only))
        throw UsageError{"unknown codec '" + only + "'"};
    // Check the output folder before the long run.
    const std::string out = args.get("out", "");
    if (!out.empty()) {
        std::error_code ec;
        const fs::path parent = fs::path(out).parent_path();
        if (!parent.empty()) fs::create_directories(parent, ec);
        if (!parent.empty() && !fs::is_directory(parent, ec)) {
            std::cerr << "slstudio-cli accuracy: cannot create the folder of '" << out << "'\n";
            return kOutputFailed;
        }
    }
    sim::VirtualRig rig =
        args.has("rig") ? sim::VirtualRig::load(args.get("rig")) : sim::VirtualRig::loadDefault();
    if (args.has("seed"))
        rig.radiometry.seed = static_cast<std::uint64_t>(std::max(0, args.getInt("seed", 1)));
    const std::string sceneName =
        args.has("scene") ? args.get("scene") : "resources/virtual/default_scene.yml";
    sim::Scene scene =
        args.has("scene") ? sim::Scene::load(args.get("scene")) : sim::Scene::loadDefault();

    std::cerr << "scene: " << sceneName << "\n";
    const sim::VirtualScanner sceneScanner(rig, std::move(scene));
    const auto sceneRows = runScene(
        sceneScanner, {CodecDir::Horizontal, CodecDir::Vertical, CodecDir::Both}, repeat, only);
    std::cerr << "scene: plane at 500 mm\n";
    sim::Scene plane;
    plane.surfaces.push_back(sim::Surface::plane(sim::Pose{cv::Matx33d::eye(), {0, 0, 500}}, 0, 0,
                                                 sim::Albedo::uniform(0.7)));
    const sim::VirtualScanner planeScanner(rig, std::move(plane));
    const auto planeRows = runScene(planeScanner, {CodecDir::Horizontal}, repeat, only);

    const auto& r = rig.radiometry;
    std::ostringstream md;
    md << "# Accuracy of the codecs on the virtual scanner\n\n"
       << "Generated by `slstudio-cli accuracy --out docs/accuracy.md` "
          "(src/cli/cmd_accuracy.cpp);\n"
       << "do not edit by hand: rerun the command after adding or changing a codec. Every\n"
       << "registered (non-internal) codec is listed for every direction it supports.\n\n"
       << "**Setup.** "
       << (args.has("rig") ? "The rig " + args.get("rig") : std::string("The shipped default virtual rig"))
       << " (camera " << rig.cameraSize().width << "×" << rig.cameraSize().height << ", projector "
       << rig.projectorSize().width << "×" << rig.projectorSize().height
       << ", see docs/virtual-scanner.md) with " << (args.has("rig") ? "its" : "its realistic")
       << " noise: shot noise at "
       << r.camera.electronsPerDn << " e⁻/DN, read noise " << r.camera.readNoiseDn
       << " DN, black level " << r.camera.blackLevelDn << " DN, ambient " << r.ambient
       << ", projector black level " << r.projector.blackLevel << ", gamma " << r.projector.gamma
       << ", noise seed " << r.seed << ", 8-bit quantisation. Frames are "
       << "decoded by the codec's decoder and triangulated by the Triangulator (camera rays on "
       << "the raw grid"
       << (cv::norm(cv::Mat(rig.calibration.kp)) > 0 ? ", projector distortion corrected" : "")
       << "); the organised cloud is compared pixel by pixel with the ground-truth depth.\n\n"
       << "**Columns.** RMS: RMS of (measured − true) depth over the ground-truth-valid pixels "
       << "that the codec reconstructed; RMS ≤1 mm: the same without outliers; P95: 95th "
       << "percentile of |error|; Completeness: reconstructed share of the pixels that see a "
       << "surface lit by the projector; Outliers: share of reconstructed pixels with |error| > "
       << "1 mm; Decode: median of " << repeat
       << " decodes of one sequence (after a first, untimed one) with "
       << cv::getNumThreads() << " threads on the machine that ran the command ("
       << std::thread::hardware_concurrency() << " hardware threads; wall-clock, so it varies "
       << "with the machine's load).\n\n"
       << directionsNote(rig)
       << "## Scene " << sceneName << "\n\n"
       << (args.has("scene")
               ? std::string()
               : "Vase, ball, box and peg on a table in front of a wall, 450–750 mm; ")
       << sceneScanner.groundTruth().countValid() << " ground-truth-valid pixels."
       << (args.has("scene") ? ""
                             : " The table is lit at grazing incidence, so codecs with a "
                               "modulation threshold leave much of it out.")
       << "\n\n"
       << table(sceneRows) << "\n"
       << "## Plane at 500 mm\n\n"
       << "Fronto-parallel plane, albedo 0.7, " << planeScanner.groundTruth().countValid()
       << " ground-truth-valid pixels.\n\n"
       << table(planeRows);

    if (out.empty()) {
        std::cout << md.str();
        return kOk;
    }
    writeFileAtomically(out, [&](const std::string& tmp) {
        std::ofstream f(tmp);
        f << md.str();
        if (!f) throw CloudIoError("cannot write '" + out + "'");
    });
    std::cout << "wrote " << out << "\n";
    return kOk;
}

}  // namespace

SL_CLI_COMMAND(Command{
    "accuracy",
    "accuracy table of every codec on the virtual scanner (Markdown)",
    "usage: slstudio-cli accuracy [--out FILE.md] [--rig R] [--scene S] [--seed N]\n"
    "                             [--repeat N] [--codec C]\n\n"
    "Renders each registered codec's sequence (every supported direction) of the default scene\n"
    "and of a plane at 500 mm with the virtual scanner, decodes and triangulates it, and\n"
    "compares with the ground truth: RMS, inlier RMS and 95th-percentile depth error (mm),\n"
    "completeness (%), outliers > 1 mm (%) and decode time (median of N decodes after a first,\n"
    "untimed one, default 3).\n"
    "Writes Markdown to FILE (atomically) or prints it. The project's table is made with\n"
    "  slstudio-cli accuracy --out docs/accuracy.md\n\n"
    "  --rig R / --scene S   as for 'simulate' (default: the shipped rig and scene)\n"
    "  --codec C             only this codec (for a quick look)\n\n"
    "Exit codes: 0 ok, 2 bad command line, 3 unreadable rig/scene, 4 output not writable.\n",
    {},
    runAccuracy});

}  // namespace sl::cli
