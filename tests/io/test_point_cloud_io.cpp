// PLY/PCD export through PCL: content, organisation, NaN handling, atomic writes.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/point_cloud_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace sl {
namespace {

PointCloud makeCloud() {
    PointCloud c;
    c.xyz.create(20, 30, CV_32FC3);
    c.shading.create(20, 30, CV_8U);
    for (int y = 0; y < 20; ++y)
        for (int x = 0; x < 30; ++x) {
            const bool valid = (x + y) % 3 != 0;
            const float nan = std::numeric_limits<float>::quiet_NaN();
            c.xyz.at<cv::Vec3f>(y, x) = valid ? cv::Vec3f(x * 1.5f, y * -2.f, 400.f + x + y)
                                              : cv::Vec3f(nan, nan, nan);
            c.shading.at<uchar>(y, x) = static_cast<uchar>(x * 8);
        }
    return c;
}

int filesIn(const std::string& dir) {
    int n = 0;
    for (auto& e : fs::directory_iterator(dir)) n += e.is_regular_file();
    return n;
}

TEST(PointCloudIo, PlyHoldsOnlyValidPointsWithColour) {
    const std::string dir = test::makeTempDir("ply");
    const PointCloud c = makeCloud();
    writePointCloud(dir + "/cloud.ply", c);
    std::ifstream f(dir + "/cloud.ply", std::ios::binary);
    std::string header;
    std::getline(f, header);
    EXPECT_EQ(header, "ply");
    std::getline(f, header);
    EXPECT_EQ(header, "format binary_little_endian 1.0");
    const PointCloud r = readPointCloud(dir + "/cloud.ply");
    EXPECT_EQ(r.xyz.rows * r.xyz.cols, c.countValid());
    EXPECT_EQ(r.countValid(), c.countValid());
    // First valid point is (1,0): x=1.5, colour 8.
    EXPECT_FLOAT_EQ(r.xyz.at<cv::Vec3f>(0, 0)[0], 1.5f);
    EXPECT_EQ(r.shading.at<uchar>(0, 0), 8);
    EXPECT_EQ(filesIn(dir), 1);
}

TEST(PointCloudIo, PcdIsOrganisedWithNaNInBinaryAndAscii) {
    const std::string dir = test::makeTempDir("pcd");
    const PointCloud c = makeCloud();
    writePointCloud(dir + "/b.pcd", c, CloudFormat::PcdBinary);
    writePointCloud(dir + "/a.pcd", c, CloudFormat::PcdAscii);
    for (const char* name : {"/b.pcd", "/a.pcd"}) {
        const PointCloud r = readPointCloud(dir + name);
        ASSERT_EQ(r.size(), c.size()) << name;
        EXPECT_TRUE(std::isnan(r.xyz.at<cv::Vec3f>(0, 0)[2])) << name;
        EXPECT_NEAR(r.xyz.at<cv::Vec3f>(5, 8)[2], 413.f, 1e-3) << name;
        EXPECT_EQ(r.shading.at<uchar>(5, 8), 64) << name;
        EXPECT_EQ(r.countValid(), c.countValid()) << name;
    }
    std::ifstream a(dir + "/a.pcd");
    std::string all((std::istreambuf_iterator<char>(a)), std::istreambuf_iterator<char>());
    EXPECT_NE(all.find("DATA ascii"), std::string::npos);
    EXPECT_NE(all.find("WIDTH 30"), std::string::npos);
    EXPECT_NE(all.find("HEIGHT 20"), std::string::npos);
}

TEST(PointCloudIo, FailedWriteLeavesExistingFileIntact) {
    const std::string dir = test::makeTempDir("atomic");
    const PointCloud c = makeCloud();
    writePointCloud(dir + "/keep.ply", c);
    const auto before = fs::file_size(dir + "/keep.ply");
    // An all-invalid cloud cannot be exported as PLY: the old file must survive unchanged.
    PointCloud empty = c;
    empty.xyz = cv::Mat(20, 30, CV_32FC3, cv::Scalar::all(std::numeric_limits<float>::quiet_NaN()));
    EXPECT_THROW(writePointCloud(dir + "/keep.ply", empty), CloudIoError);
    EXPECT_EQ(fs::file_size(dir + "/keep.ply"), before);
    // A writer that throws midway leaves neither a partial target nor a temporary file.
    EXPECT_THROW(writeFileAtomically(dir + "/partial.bin",
                                     [](const std::string& tmp) {
                                         std::ofstream(tmp) << "half";
                                         throw CloudIoError("disk full");
                                     }),
                 CloudIoError);
    EXPECT_FALSE(fs::exists(dir + "/partial.bin"));
    EXPECT_EQ(filesIn(dir), 1);
    EXPECT_THROW(writePointCloud(dir + "/missing/x.ply", c), CloudIoError);
    EXPECT_THROW(writePointCloud(dir + "/x.xyz", c), CloudIoError);
}

}  // namespace
}  // namespace sl
