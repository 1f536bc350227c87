// `slstudio-cli evaluate`: compares a reconstructed point cloud with simulator ground truth.
#include <filesystem>
#include <iostream>

#include "cli/command.h"
#include "core/calibration/calibration_data.h"
#include "core/error.h"
#include "core/io/point_cloud_io.h"
#include "core/sim/evaluation.h"

namespace fs = std::filesystem;

namespace sl::cli {
namespace {

int runEvaluate(const Args& args) {
    args.allowOnly({"cloud", "truth", "calibration", "outlier-mm"});
    const std::string cloudPath = args.get("cloud");
    const std::string truthDir = args.get("truth");
    const double threshold = args.getDouble("outlier-mm", 1.0);
    if (!(threshold > 0)) throw UsageError{"option --outlier-mm must be positive"};

    const sim::GroundTruth truth = sim::GroundTruth::load(truthDir);
    PointCloud cloud;
    try {
        cloud = readPointCloud(cloudPath);
    } catch (const CloudIoError& e) {
        // Reading is input, not output: report it as bad input.
        throw Error(e.what());
    }
    sim::DepthErrorStats s;
    if (cloud.xyz.size() == truth.depth.size()) {
        s = sim::evaluateOrganised(cloud.xyz, truth, threshold);
        std::cout << "matching: per pixel (organised cloud)\n";
    } else {
        const std::string calPath =
            args.get("calibration", (fs::path(truthDir) / "calibration.xml").string());
        const CalibrationData cal = CalibrationData::load(calPath);
        if (cal.frameSize() != truth.depth.size())
            throw Error("calibration '" + calPath + "' is for " + std::to_string(cal.frameWidth) +
                        "x" + std::to_string(cal.frameHeight) + " frames, the ground truth is " +
                        std::to_string(truth.depth.cols) + "x" + std::to_string(truth.depth.rows));
        s = sim::evaluateUnorganised(cloud.xyz, truth, cal, threshold);
        std::cout << "matching: by projection into the camera (" << cloud.xyz.total()
                  << " points)\n";
    }
    std::cout << s.report();
    return s.compared > 0 ? kOk : kFailure;
}

}  // namespace

SL_CLI_COMMAND(Command{
    "evaluate",
    "depth error of a point cloud against simulator ground truth",
    "usage: slstudio-cli evaluate --cloud FILE --truth DIR [--calibration XML] [--outlier-mm T]\n\n"
    "Compares the cloud FILE (.pcd or .ply) with the ground truth written by 'simulate' in DIR\n"
    "and prints, over the ground-truth-valid pixels: RMS, inlier RMS, mean and 95th-percentile\n"
    "depth error (mm), completeness (%), outlier rate (|error| > T mm, default 1) and the\n"
    "number of points where the truth has no lit surface. An organised cloud of the camera\n"
    "size is compared pixel by pixel; any other cloud is matched by projecting its points into\n"
    "the camera with DIR/calibration.xml (or --calibration).\n\n"
    "Exit codes: 0 ok, 1 no point could be compared, 2 bad command line, 3 unreadable input.\n",
    {},
    runEvaluate});

}  // namespace sl::cli
