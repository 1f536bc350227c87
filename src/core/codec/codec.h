// The codec framework: an Encoder makes the projector patterns, a Decoder turns the captured
// frame sequence into per-pixel projector coordinates (up/vp), a validity mask and a shading
// image. Codecs register themselves by name (spec §1.1) with SL_REGISTER_CODEC next to their
// definition; nothing else needs to change to add one.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace sl {

// Direction bit field, integer values as stored in the setting `pattern/direction`.
enum class CodecDir : int { None = 0, Horizontal = 1, Vertical = 2, Both = 3 };

inline bool hasHorizontal(CodecDir d) { return (static_cast<int>(d) & 1) != 0; }
inline bool hasVertical(CodecDir d) { return (static_cast<int>(d) & 2) != 0; }
// Parses "h", "v", "both" (also "horizontal", "vertical", "1", "2", "3"); throws CodecError.
CodecDir parseCodecDir(const std::string& text);
std::string toString(CodecDir d);  // "h", "v" or "both"

// A captured sequence: N 8-bit single-channel frames of equal size.
using FrameSequence = std::vector<cv::Mat>;

// Decoder output. `up` (CV_32F, projector columns) is present when the direction has the
// horizontal bit, `vp` (CV_32F, projector rows) with the vertical bit; a missing one is empty.
// `mask` is CV_8U, 0 = invalid, 255 = valid. `shading` is CV_8U (modulation or albedo).
struct DecodedMaps {
    cv::Mat up;
    cv::Mat vp;
    cv::Mat mask;
    cv::Mat shading;

    cv::Size size() const { return mask.size(); }
};

// What every codec is built from: the projector pattern space (W x H) and the direction.
struct CodecParams {
    int screenCols = 0;  // W
    int screenRows = 0;  // H
    CodecDir dir = CodecDir::Horizontal;
};

class Encoder {
public:
    explicit Encoder(const CodecParams& p) : params_(p) {}
    virtual ~Encoder() = default;

    virtual int numPatterns() const = 0;
    // Pattern k as CV_8UC1. May be smaller than the screen (1xW row, Hx1 column, 1x1 flat):
    // it is meant to be tiled (see fullPattern).
    virtual cv::Mat pattern(int k) const = 0;

    // Pattern k tiled to the full H x W screen (spec §1.1: repeat, then crop top-left).
    cv::Mat fullPattern(int k) const;

    CodecDir dir() const { return params_.dir; }
    const CodecParams& params() const { return params_; }

protected:
    CodecParams params_;
};

class Decoder {
public:
    explicit Decoder(const CodecParams& p) : params_(p) {}
    virtual ~Decoder() = default;

    virtual int numPatterns() const = 0;
    // Decodes a complete sequence. Implementations call checkFrames() first.
    virtual DecodedMaps decode(const FrameSequence& frames) const = 0;

    CodecDir dir() const { return params_.dir; }
    const CodecParams& params() const { return params_; }

protected:
    // Throws FrameError unless there are numPatterns() non-empty CV_8UC1 frames of one size.
    void checkFrames(const FrameSequence& frames) const;
    CodecParams params_;
};

// What the registry knows about a codec.
struct CodecInfo {
    std::string name;         // factory key, e.g. "PhaseShift2x3"
    std::string description;  // one line for listings
    int dirs = 3;             // supported directions: bit 1 = horizontal, bit 2 = vertical;
                              // "both" is allowed when both bits are set
    bool internal = false;    // not offered to users (the Calibration codec)
    std::function<std::unique_ptr<Encoder>(const CodecParams&)> makeEncoder;
    std::function<std::unique_ptr<Decoder>(const CodecParams&)> makeDecoder;

    bool supports(CodecDir d) const {
        const int bits = static_cast<int>(d);
        return bits != 0 && (bits & dirs) == bits;
    }
};

class CodecRegistry {
public:
    static CodecRegistry& instance();

    // Returns true so that it can initialise a static (see SL_REGISTER_CODEC).
    bool add(CodecInfo info);
    // nullptr if unknown.
    const CodecInfo* find(const std::string& name) const;
    // Sorted names; internal codecs only when asked for.
    std::vector<std::string> names(bool includeInternal = false) const;

    // Throw CodecError naming the codec for an unknown name or an unsupported direction.
    std::unique_ptr<Encoder> createEncoder(const std::string& name, const CodecParams& p) const;
    std::unique_ptr<Decoder> createDecoder(const std::string& name, const CodecParams& p) const;

private:
    const CodecInfo& checked(const std::string& name, const CodecParams& p) const;
    std::vector<CodecInfo> codecs_;
};

}  // namespace sl

#define SL_CODEC_CONCAT_(a, b) a##b
#define SL_CODEC_CONCAT(a, b) SL_CODEC_CONCAT_(a, b)

// One line next to a codec's definition:
//   SL_REGISTER_CODEC("MyCodec", "what it does", 3, false, MyEncoder, MyDecoder);
#define SL_REGISTER_CODEC(NAME, DESCRIPTION, DIRS, INTERNAL, ENCODER, DECODER)                     \
    static const bool SL_CODEC_CONCAT(slCodecRegistered_, __LINE__) =                             \
        ::sl::CodecRegistry::instance().add(::sl::CodecInfo{                                      \
            NAME, DESCRIPTION, DIRS, INTERNAL,                                                    \
            [](const ::sl::CodecParams& p) -> std::unique_ptr<::sl::Encoder> {                    \
                return std::make_unique<ENCODER>(p);                                              \
            },                                                                                    \
            [](const ::sl::CodecParams& p) -> std::unique_ptr<::sl::Decoder> {                    \
                return std::make_unique<DECODER>(p);                                              \
            }})
