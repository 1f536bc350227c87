// calibration.xml (spec §3.6): round trip, exact format, clear errors for malformed files.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/core/persistence.hpp>

#include "core/calibration/calibration_data.h"
#include "core/error.h"
#include "support/test_support.h"

namespace sl {
namespace {

CalibrationData sample() {
    CalibrationData c;
    c.Kc = {2195.12036, 0, 843.5, 0, 2195.12036, 675.5, 0, 0, 1};
    c.kc = {-0.0580352657, 0.001, 0.0002, -0.0003, 0.004};
    c.Kp = {2601.52563, 0, 866.541504, 0, 2601.52563, 1109.11121, 0, 0, 1};
    c.kp = {-0.0314900056, 0, 0, 0, 0};
    c.Rp = {0.964402318, -0.120346159, 0.235467508, 0.153437316, 0.979882836, -0.127619177,
            -0.215372086, 0.159205735, 0.963466883};
    c.Tp = {-145.282562, -36.4983406, 67.9231644};
    c.cam_error = 0.2821365259967239;
    c.proj_error = 0.4626413576804988;
    c.stereo_error = 0.42199749739974501;
    c.frameWidth = 1688;
    c.frameHeight = 1352;
    c.screenResX = 1824;
    c.screenResY = 1140;
    return c;
}

std::string write(const std::string& dir, const std::string& name, const std::string& text) {
    const std::string p = dir + "/" + name;
    std::ofstream(p) << text;
    return p;
}

TEST(CalibrationData, RoundTripPreservesEveryValue) {
    const std::string dir = test::makeTempDir("calxml");
    const CalibrationData c = sample();
    c.save(dir + "/calibration.xml");
    const CalibrationData r = CalibrationData::load(dir + "/calibration.xml");
    // Matrices are stored as float (dt "f", as the original), scalars as double.
    for (int i = 0; i < 9; ++i) {
        EXPECT_EQ(r.Kc.val[i], static_cast<double>(static_cast<float>(c.Kc.val[i])));
        EXPECT_EQ(r.Kp.val[i], static_cast<double>(static_cast<float>(c.Kp.val[i])));
        EXPECT_EQ(r.Rp.val[i], static_cast<double>(static_cast<float>(c.Rp.val[i])));
    }
    for (int i = 0; i < 5; ++i) {
        EXPECT_EQ(r.kc[i], static_cast<double>(static_cast<float>(c.kc[i])));
        EXPECT_EQ(r.kp[i], static_cast<double>(static_cast<float>(c.kp[i])));
    }
    for (int i = 0; i < 3; ++i) EXPECT_EQ(r.Tp[i], static_cast<double>(static_cast<float>(c.Tp[i])));
    EXPECT_DOUBLE_EQ(r.cam_error, c.cam_error);
    EXPECT_DOUBLE_EQ(r.proj_error, c.proj_error);
    EXPECT_DOUBLE_EQ(r.stereo_error, c.stereo_error);
    EXPECT_EQ(r.frameWidth, 1688);
    EXPECT_EQ(r.frameHeight, 1352);
    EXPECT_EQ(r.screenResX, 1824);
    EXPECT_EQ(r.screenResY, 1140);
    // A second round trip is bit-exact.
    r.save(dir + "/again.xml");
    const CalibrationData r2 = CalibrationData::load(dir + "/again.xml");
    EXPECT_EQ(cv::norm(cv::Mat(r2.Kp), cv::Mat(r.Kp)), 0.0);
    EXPECT_EQ(cv::norm(cv::Mat(r2.Tp), cv::Mat(r.Tp)), 0.0);
}

TEST(CalibrationData, WritesTheSpecFormat) {
    const std::string dir = test::makeTempDir("calfmt");
    sample().save(dir + "/calibration.xml");
    cv::FileStorage fs(dir + "/calibration.xml", cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened());
    for (const char* key : {"Kc", "kc", "Kp", "kp", "Rp", "Tp"}) {
        cv::Mat m;
        fs[key] >> m;
        EXPECT_EQ(m.type(), CV_32F) << key;
    }
    cv::Mat kc, tp;
    fs["kc"] >> kc;
    fs["Tp"] >> tp;
    EXPECT_EQ(kc.size(), cv::Size(1, 5));
    EXPECT_EQ(tp.size(), cv::Size(1, 3));
    EXPECT_TRUE(fs["frameWidth"].isInt());
    EXPECT_TRUE(fs["cam_error"].isReal());
    // No temporary files are left behind.
    int files = 0;
    for (auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
    EXPECT_EQ(files, 1);
}

TEST(CalibrationData, ReadsTheShippedExample) {
    SL_REQUIRE_EXAMPLE_DATA();
    const CalibrationData c = CalibrationData::load(test::examplePath("calibration/calibration.xml"));
    EXPECT_NEAR(c.Kc(0, 0), 2195.12036, 1e-3);
    EXPECT_NEAR(c.Kp(1, 2), 1109.11121, 1e-3);
    EXPECT_NEAR(c.Tp[0], -145.282562, 1e-4);
    EXPECT_EQ(c.screenResX, 1824);
}

std::string expectLoadError(const std::string& path) {
    try {
        CalibrationData::load(path);
    } catch (const CalibrationError& e) {
        return e.what();
    }
    ADD_FAILURE() << "no error for " << path;
    return "";
}

TEST(CalibrationData, MalformedFilesAreRejectedWithFileAndKey) {
    const std::string dir = test::makeTempDir("calbad");
    sample().save(dir + "/good.xml");
    std::ifstream in(dir + "/good.xml");
    const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

    auto variant = [&](const std::string& name, const std::string& from, const std::string& to) {
        std::string t = good;
        const auto pos = t.find(from);
        EXPECT_NE(pos, std::string::npos) << from;
        t.replace(pos, from.size(), to);
        return write(dir, name, t);
    };
    // Missing key.
    {
        const std::string p = variant("missing.xml", "<screenResY>1140</screenResY>", "");
        const std::string m = expectLoadError(p);
        EXPECT_NE(m.find("missing.xml"), std::string::npos) << m;
        EXPECT_NE(m.find("screenResY"), std::string::npos) << m;
    }
    // Wrong matrix shape: Kc declared 3x2 with 6 values.
    {
        std::string t = good;
        const auto pos = t.find("<Kc");
        const auto rowsPos = t.find("<cols>3</cols>", pos);
        t.replace(rowsPos, 14, "<cols>2</cols>");
        const auto dataPos = t.find("<data>", pos);
        const auto dataEnd = t.find("</data>", pos);
        t.replace(dataPos, dataEnd - dataPos, "<data>1 0 0 1 0 0");
        const std::string m = expectLoadError(write(dir, "shape.xml", t));
        EXPECT_NE(m.find("Kc"), std::string::npos) << m;
        EXPECT_NE(m.find("3x3"), std::string::npos) << m;
    }
    // Non-finite value.
    {
        const auto p = variant("nan.xml", "<stereo_error>", "<stereo_error>nan</stereo_error><x>");
        const std::string m = expectLoadError(p);
        EXPECT_NE(m.find("nan.xml"), std::string::npos) << m;
    }
    // Not XML at all, and a missing file.
    EXPECT_NE(expectLoadError(write(dir, "garbage.xml", "this is not xml <<<")).find("garbage.xml"),
              std::string::npos);
    EXPECT_NE(expectLoadError(dir + "/nope.xml").find("does not exist"), std::string::npos);
    // Non-positive frame size.
    {
        const auto p = variant("size.xml", "<frameWidth>1688</frameWidth>", "<frameWidth>0</frameWidth>");
        const std::string m = expectLoadError(p);
        EXPECT_NE(m.find("frameWidth"), std::string::npos) << m;
    }
}

TEST(CalibrationData, ExportsSlcalibAndMatlab) {
    const std::string dir = test::makeTempDir("calexp");
    CalibrationData c = sample();
    c.calibrationDate = "2026-12-14 10:00:00";
    c.exportAs(dir + "/c.slcalib");
    c.exportAs(dir + "/c.m");
    std::ifstream s(dir + "/c.slcalib");
    std::string line;
    std::getline(s, line);
    EXPECT_EQ(line, "#V1.0 SLStudio calibration");
    std::getline(s, line);
    EXPECT_EQ(line, "#Calibration time: 2026-12-14 10:00:00");
    std::getline(s, line);
    EXPECT_EQ(line, "Kc");
    std::getline(s, line);
    EXPECT_EQ(line, "2195.120360 0.000000 843.500000");
    std::ifstream m(dir + "/c.m");
    std::string all((std::istreambuf_iterator<char>(m)), std::istreambuf_iterator<char>());
    EXPECT_EQ(all.rfind("%%SLStudio calibration", 0), 0u);
    EXPECT_NE(all.find("Tp = [-145.282562; -36.498341; 67.923164];"), std::string::npos) << all;
    EXPECT_THROW(c.exportAs(dir + "/c.txt"), CalibrationError);
}

}  // namespace
}  // namespace sl
