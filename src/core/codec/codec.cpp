#include "core/codec/codec.h"

#include <algorithm>

#include "core/error.h"

namespace sl {

CodecDir parseCodecDir(const std::string& text) {
    std::string t = text;
    std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
    if (t == "h" || t == "horizontal" || t == "1") return CodecDir::Horizontal;
    if (t == "v" || t == "vertical" || t == "2") return CodecDir::Vertical;
    if (t == "both" || t == "hv" || t == "3") return CodecDir::Both;
    throw CodecError("unknown direction '" + text + "' (expected h, v or both)");
}

std::string toString(CodecDir d) {
    switch (d) {
        case CodecDir::Horizontal: return "h";
        case CodecDir::Vertical: return "v";
        case CodecDir::Both: return "both";
        default: return "none";
    }
}

cv::Mat Encoder::fullPattern(int k) const {
    cv::Mat p = pattern(k);
    const int W = params_.screenCols, H = params_.screenRows;
    if (p.rows == H && p.cols == W) return p;
    cv::Mat tiled = cv::repeat(p, H / p.rows + 1, W / p.cols + 1);
    return tiled(cv::Rect(0, 0, W, H)).clone();
}

void Decoder::checkFrames(const FrameSequence& frames) const {
    const int n = numPatterns();
    if (static_cast<int>(frames.size()) != n)
        throw FrameError("decoder needs " + std::to_string(n) + " frames, got " +
                         std::to_string(frames.size()));
    for (size_t i = 0; i < frames.size(); ++i) {
        const cv::Mat& f = frames[i];
        if (f.empty()) throw FrameError("frame " + std::to_string(i) + " is empty");
        if (f.type() != CV_8UC1)
            throw FrameError("frame " + std::to_string(i) + " is not 8-bit single-channel");
        if (f.size() != frames[0].size())
            throw FrameError("frame " + std::to_string(i) + " is " + std::to_string(f.cols) +
                             "x" + std::to_string(f.rows) + ", frame 0 is " +
                             std::to_string(frames[0].cols) + "x" +
                             std::to_string(frames[0].rows));
    }
}

CodecRegistry& CodecRegistry::instance() {
    static CodecRegistry registry;
    return registry;
}

bool CodecRegistry::add(CodecInfo info) {
    auto it = std::find_if(codecs_.begin(), codecs_.end(),
                           [&](const CodecInfo& c) { return c.name == info.name; });
    if (it != codecs_.end())
        *it = std::move(info);
    else
        codecs_.push_back(std::move(info));
    return true;
}

const CodecInfo* CodecRegistry::find(const std::string& name) const {
    for (const auto& c : codecs_)
        if (c.name == name) return &c;
    return nullptr;
}

std::vector<std::string> CodecRegistry::names(bool includeInternal) const {
    std::vector<std::string> out;
    for (const auto& c : codecs_)
        if (includeInternal || !c.internal) out.push_back(c.name);
    std::sort(out.begin(), out.end());
    return out;
}

const CodecInfo& CodecRegistry::checked(const std::string& name, const CodecParams& p) const {
    const CodecInfo* info = find(name);
    if (!info) {
        std::string known;
        for (const auto& n : names()) known += (known.empty() ? "" : ", ") + n;
        throw CodecError("unknown codec '" + name + "' (known: " + known + ")");
    }
    if (!info->supports(p.dir))
        throw CodecError("codec '" + name + "' does not support direction '" + toString(p.dir) +
                         "'");
    if (p.screenCols <= 1 || p.screenRows <= 1)
        throw CodecError("codec '" + name + "': invalid projector size " +
                         std::to_string(p.screenCols) + "x" + std::to_string(p.screenRows));
    return *info;
}

std::unique_ptr<Encoder> CodecRegistry::createEncoder(const std::string& name,
                                                      const CodecParams& p) const {
    return checked(name, p).makeEncoder(p);
}

std::unique_ptr<Decoder> CodecRegistry::createDecoder(const std::string& name,
                                                      const CodecParams& p) const {
    return checked(name, p).makeDecoder(p);
}

}  // namespace sl
