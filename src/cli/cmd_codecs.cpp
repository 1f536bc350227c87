// `slstudio-cli codecs`: lists the registered codecs and their pattern counts.
#include <cstdio>
#include <iostream>

#include "cli/command.h"
#include "core/codec/codec.h"

namespace sl::cli {
namespace {

int runCodecs(const Args& args) {
    args.allowOnly({"screen", "all"});
    const auto [W, H] = parseSize(args.get("screen", "1824x1140"), "screen");
    const auto& reg = CodecRegistry::instance();
    std::printf("%-22s %5s %5s %5s  %s\n", "codec", "h", "v", "both", "description");
    for (const auto& name : reg.names(args.flag("all"))) {
        const CodecInfo* info = reg.find(name);
        std::string counts[3];
        const CodecDir dirs[3] = {CodecDir::Horizontal, CodecDir::Vertical, CodecDir::Both};
        for (int i = 0; i < 3; ++i)
            counts[i] = info->supports(dirs[i])
                            ? std::to_string(info->makeEncoder({W, H, dirs[i]})->numPatterns())
                            : "-";
        std::printf("%-22s %5s %5s %5s  %s\n", name.c_str(), counts[0].c_str(), counts[1].c_str(),
                    counts[2].c_str(), info->description.c_str());
    }
    return kOk;
}

SL_CLI_COMMAND({"codecs", "list the registered codecs and their pattern counts",
                "usage: slstudio-cli codecs [--screen WxH] [--all]\n\n"
                "Lists every registered codec with its number of patterns for the horizontal,\n"
                "vertical and both-directions variants ('-' where a direction is unsupported).\n\n"
                "  --screen WxH   projector pattern size used for the counts (default 1824x1140)\n"
                "  --all          also list internal codecs (Calibration)\n",
                {"all"}, runCodecs});

}  // namespace
}  // namespace sl::cli
