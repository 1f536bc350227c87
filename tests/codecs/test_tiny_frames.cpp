// Degenerate frame sizes (one pixel, one row, one column, a few pixels) must decode without a
// crash or an out-of-bounds access: maps of the frame size, coordinates finite where valid.
#include <cmath>

#include <gtest/gtest.h>

#include "codec_test_util.h"
#include "core/codec/codec.h"

namespace sl::test {
namespace {

TEST(TinyFrames, EveryCodecDecodesDegenerateSizes) {
    for (const std::string& name : CodecRegistry::instance().names()) {
        const CodecInfo* info = CodecRegistry::instance().find(name);
        for (CodecDir dir : {CodecDir::Horizontal, CodecDir::Vertical, CodecDir::Both}) {
            if (!info->supports(dir)) continue;
            const CodecParams params{912, 570, dir};
            auto enc = CodecRegistry::instance().createEncoder(name, params);
            auto dec = CodecRegistry::instance().createDecoder(name, params);
            for (const cv::Size size : {cv::Size(1, 1), cv::Size(7, 1), cv::Size(1, 9), cv::Size(3, 2), cv::Size(17, 5)}) {
                const SyntheticView view = planeView(size.width, size.height);
                const FrameSequence frames = renderFrames(*enc, view);
                DecodedMaps maps;
                ASSERT_NO_THROW(maps = dec->decode(frames)) << name << " " << toString(dir) << " " << size;
                ASSERT_EQ(maps.mask.size(), size) << name << " " << toString(dir);
                for (const cv::Mat* m : {&maps.up, &maps.vp}) {
                    if (m->empty()) continue;
                    ASSERT_EQ(m->size(), size) << name;
                    for (int y = 0; y < size.height; ++y)
                        for (int x = 0; x < size.width; ++x)
                            if (maps.mask.at<uchar>(y, x)) {
                                EXPECT_TRUE(std::isfinite(m->at<float>(y, x))) << name << " " << size;
                            }
                }
            }
        }
    }
}

}  // namespace
}  // namespace sl::test
