// `slstudio-cli patterns`: writes a codec's full-screen pattern images.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <opencv2/imgcodecs.hpp>

#include "cli/command.h"
#include "core/codec/codec.h"
#include "core/error.h"

namespace sl::cli {
namespace {

int runPatterns(const Args& args) {
    args.allowOnly({"codec", "screen", "dir", "out"});
    const std::string codec = args.get("codec");
    const auto [W, H] = parseSize(args.get("screen"), "screen");
    const CodecDir dir = args.getDir();
    const std::string out = args.get("out");
    std::unique_ptr<Encoder> enc;
    try {
        enc = CodecRegistry::instance().createEncoder(codec, {W, H, dir});
    } catch (const CodecError& e) {
        throw UsageError{e.what()};
    }
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (!std::filesystem::is_directory(out, ec)) {
        std::cerr << "slstudio-cli patterns: cannot create folder '" << out << "'\n";
        return kOutputFailed;
    }
    for (int k = 0; k < enc->numPatterns(); ++k) {
        char name[64];
        std::snprintf(name, sizeof name, "pattern_%02d.png", k);
        const std::string path = (std::filesystem::path(out) / name).string();
        if (!cv::imwrite(path, enc->fullPattern(k))) {
            std::cerr << "slstudio-cli patterns: cannot write '" << path << "'\n";
            return kOutputFailed;
        }
    }
    std::cout << "wrote " << enc->numPatterns() << " patterns (" << W << "x" << H << ", "
              << codec << ", " << toString(dir) << ") to " << out << "\n";
    return kOk;
}

SL_CLI_COMMAND({"patterns", "write a codec's projector patterns as images",
                "usage: slstudio-cli patterns --codec C --screen WxH [--dir h|v|both] --out DIR\n\n"
                "Writes pattern_00.png ... (8-bit grey, full screen size) in projection order.\n\n"
                "  --codec C      codec name (see 'slstudio-cli codecs')\n"
                "  --screen WxH   projector pattern size, e.g. 1824x1140\n"
                "  --dir D        h (columns, default), v (rows) or both\n"
                "  --out DIR      output folder (created if needed)\n",
                {}, runPatterns});

}  // namespace
}  // namespace sl::cli
