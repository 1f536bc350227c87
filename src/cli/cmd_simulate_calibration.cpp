// `slstudio-cli simulate-calibration`: renders a whole calibration set with the virtual
// scanner (one 12-frame Calibration sequence per board pose) plus the rig's true parameters.
#include <iostream>

#include "cli/command.h"
#include "core/calibration/virtual_calibration.h"
#include "core/error.h"
#include "core/sim/rig.h"

namespace sl::cli {
namespace {

const char* kSimCalUsage =
    "usage: slstudio-cli simulate-calibration --out DIR [options]\n\n"
    "Renders a calibration set with the virtual scanner: DIR/calseqN/frameSeq_XX.png (12\n"
    "Calibration-codec frames per board pose), DIR/true_calibration.xml (the rig) and\n"
    "DIR/poses.yml (board poses). Calibrate it with\n"
    "  slstudio-cli calibrate --frames DIR --rows R --cols C --size MM --screen WxH --out c.xml\n\n"
    "  --rig PATH        rig .yml or folder (default: the shipped virtual rig)\n"
    "  --target T        checkerboard (default) or circles\n"
    "  --rows R --cols C inner corners / circles (default 9 x 13)\n"
    "  --size MM         square size / circle pitch (default 15)\n"
    "  --diameter MM     circle diameter (default half the pitch)\n"
    "  --poses N         number of board poses (default 12)\n"
    "  --seed S          noise seed (default 1)\n"
    "  --no-noise        render without sensor noise\n"
    "  --no-background   no wall behind the board\n";

int runSimulateCalibration(const Args& args) {
    args.allowOnly({"out", "rig", "target", "rows", "cols", "size", "diameter", "poses", "seed",
                    "no-noise", "no-background", "calibration-set"});
    const std::string out = args.get("out");
    VirtualCalibrationOptions o;
    try {
        o.target.type = parseTargetType(args.get("target", "checkerboard"));
        o.target.rows = args.getInt("rows", 9);
        o.target.cols = args.getInt("cols", 13);
        o.target.spacing = args.getDouble("size", 15.0);
        o.target.validate();
    } catch (const CalibrationError& e) {
        throw UsageError{e.what()};
    }
    o.circleDiameter = args.getDouble("diameter", 0.0);
    o.poses = args.getInt("poses", 12);
    o.seed = static_cast<std::uint64_t>(args.getInt("seed", 1));
    o.background = !args.flag("no-background");
    if (o.poses < 3) throw UsageError{"--poses must be at least 3"};

    sim::VirtualRig rig = args.has("rig") ? sim::VirtualRig::load(args.get("rig"))
                                          : sim::VirtualRig::loadDefault();
    if (args.flag("no-noise")) rig.radiometry.noise = false;
    std::cerr << "rendering " << o.poses << " board poses...\n";
    const VirtualCalibrationSet set = renderVirtualCalibrationSet(rig, o);
    set.save(out);
    std::cout << "wrote " << set.sequences.size() << " sequences, true_calibration.xml and poses.yml to "
              << out << "\n"
              << "target: " << o.target.describe() << ", screen " << rig.projectorSize().width << "x"
              << rig.projectorSize().height << "\n";
    return kOk;
}

}  // namespace

SL_CLI_COMMAND({"simulate-calibration", "render a virtual calibration set (board poses)",
                kSimCalUsage, {"no-noise", "no-background"}, runSimulateCalibration});

}  // namespace sl::cli
