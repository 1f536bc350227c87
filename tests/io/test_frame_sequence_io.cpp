// Frame-sequence folders: both layouts, natural order, and every bad-input case.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/io/frame_sequence_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace sl {
namespace {

FrameSequence numbered(int n, cv::Size s = {32, 24}) {
    FrameSequence f;
    for (int i = 0; i < n; ++i) f.push_back(cv::Mat(s, CV_8U, cv::Scalar(i * 10)));
    return f;
}

std::string errorOf(const std::string& dir) {
    try {
        readFrameSequence(dir);
    } catch (const FrameError& e) {
        return e.what();
    }
    return "";
}

TEST(NaturalSort, OrdersNumbersByValue) {
    EXPECT_TRUE(naturalLess("frameSeq_2.png", "frameSeq_10.png"));
    EXPECT_FALSE(naturalLess("frameSeq_10.png", "frameSeq_2.png"));
    EXPECT_TRUE(naturalLess("seq_9", "seq_10"));
    EXPECT_TRUE(naturalLess("a01", "a2"));
}

TEST(FrameSequenceIo, WriteThenReadBmpRoundTrip) {
    const std::string dir = test::makeTempDir("frames");
    const FrameSequence in = numbered(12);
    writeFrameSequence(dir, in);
    EXPECT_TRUE(fs::exists(dir + "/frameSeq_00.bmp"));
    EXPECT_TRUE(fs::exists(dir + "/frameSeq_11.bmp"));
    // 8-bit grey BMP with palette: 1078 header bytes + padded rows (32 is a multiple of 4).
    EXPECT_EQ(fs::file_size(dir + "/frameSeq_00.bmp"), 1078u + 32u * 24u);
    const FrameSequence out = readFrameSequence(dir);
    ASSERT_EQ(out.size(), 12u);
    for (int i = 0; i < 12; ++i) EXPECT_EQ(cv::norm(in[i], out[i], cv::NORM_INF), 0.0) << i;
}

TEST(FrameSequenceIo, ReadsPatternFramesLayoutInNaturalOrder) {
    const std::string root = test::makeTempDir("seqs");
    for (int s : {1, 2, 10}) {
        const std::string d = root + "/seq_" + std::to_string(s);
        fs::create_directories(d);
        for (int i = 0; i < 12; ++i)
            cv::imwrite(d + "/patternFrames_" + std::to_string(i) + ".png",
                        cv::Mat(8, 8, CV_8U, cv::Scalar(i)));
    }
    const auto seqs = listSequenceFolders(root);
    ASSERT_EQ(seqs.size(), 3u);
    EXPECT_EQ(fs::path(seqs[2]).filename(), "seq_10");
    const FrameSequence f = readFrameSequence(seqs[0]);
    ASSERT_EQ(f.size(), 12u);
    EXPECT_EQ(f[10].at<uchar>(0, 0), 10);  // patternFrames_10 after patternFrames_9
    EXPECT_EQ(f[2].at<uchar>(0, 0), 2);
}

TEST(FrameSequenceIo, BadInputsNameTheFileAndTheProblem) {
    const std::string root = test::makeTempDir("badframes");
    // Missing folder / empty folder.
    EXPECT_NE(errorOf(root + "/nope").find("does not exist"), std::string::npos);
    fs::create_directories(root + "/empty");
    EXPECT_NE(errorOf(root + "/empty").find("holds no frames"), std::string::npos);
    // Mixed sizes.
    {
        const std::string d = root + "/mixed";
        writeFrameSequence(d, numbered(3));
        cv::imwrite(d + "/frameSeq_03.bmp", cv::Mat(30, 40, CV_8U, cv::Scalar(0)));
        const std::string m = errorOf(d);
        EXPECT_NE(m.find("frameSeq_03.bmp"), std::string::npos) << m;
        EXPECT_NE(m.find("mixed frame sizes"), std::string::npos) << m;
    }
    // 16-bit frame.
    {
        const std::string d = root + "/deep";
        writeFrameSequence(d, numbered(2), "frameSeq_", ".png");
        cv::imwrite(d + "/frameSeq_02.png", cv::Mat(24, 32, CV_16U, cv::Scalar(1000)));
        const std::string m = errorOf(d);
        EXPECT_NE(m.find("frameSeq_02.png"), std::string::npos) << m;
        EXPECT_NE(m.find("16-bit"), std::string::npos) << m;
    }
    // Unreadable (corrupt) file.
    {
        const std::string d = root + "/corrupt";
        writeFrameSequence(d, numbered(2));
        std::ofstream(d + "/frameSeq_02.bmp") << "BMnot really a bitmap";
        const std::string m = errorOf(d);
        EXPECT_NE(m.find("frameSeq_02.bmp"), std::string::npos) << m;
        EXPECT_NE(m.find("cannot be read"), std::string::npos) << m;
    }
    // Colour frame with different channels.
    {
        const std::string d = root + "/colour";
        fs::create_directories(d);
        cv::Mat c(24, 32, CV_8UC3, cv::Scalar(10, 20, 30));
        cv::imwrite(d + "/frameSeq_00.png", c);
        EXPECT_NE(errorOf(d).find("colour"), std::string::npos);
    }
    // Wrong count / size against codec and calibration.
    try {
        checkFrameSequence(numbered(5), 6, {32, 24}, "scan1");
        FAIL();
    } catch (const FrameError& e) {
        EXPECT_NE(std::string(e.what()).find("5 frames"), std::string::npos);
    }
    try {
        checkFrameSequence(numbered(6), 6, {1688, 1352}, "scan1");
        FAIL();
    } catch (const FrameError& e) {
        EXPECT_NE(std::string(e.what()).find("1688x1352"), std::string::npos);
    }
}

}  // namespace
}  // namespace sl
