// Rig and scene files: the shipped defaults, round trips, mesh formats, and clear errors for
// missing or malformed input.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/calibration/calibration_data.h"
#include "sim_test_helpers.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace sl::sim;

namespace {
void writeText(const std::string& path, const std::string& text) {
    std::ofstream(path) << text;
}
// Expects `fn` to throw an sl::Error whose message contains every string in `parts`.
template <class F>
void expectError(F fn, std::initializer_list<std::string> parts) {
    try {
        fn();
        ADD_FAILURE() << "no error thrown";
    } catch (const sl::Error& e) {
        for (const auto& p : parts)
            EXPECT_NE(std::string(e.what()).find(p), std::string::npos)
                << "message '" << e.what() << "' lacks '" << p << "'";
    }
}
}  // namespace

TEST(SimFiles, DefaultRigMatchesShippedCalibration) {
    const VirtualRig rig = VirtualRig::loadDefault();
    const sl::CalibrationData cal =
        sl::CalibrationData::load((fs::path(defaultRigDir()) / "default_calibration.xml").string());
    EXPECT_EQ(rig.cameraSize(), cv::Size(1280, 1024));
    EXPECT_EQ(rig.projectorSize(), cv::Size(1280, 800));
    EXPECT_EQ(cal.frameSize(), rig.cameraSize());
    EXPECT_EQ(cal.screenSize(), rig.projectorSize());
    EXPECT_LT(cv::norm(cal.Kc - rig.calibration.Kc), 1e-12);
    EXPECT_LT(cv::norm(cal.Kp - rig.calibration.Kp), 1e-12);
    EXPECT_LT(cv::norm(cal.Rp - rig.calibration.Rp), 1e-12);
    EXPECT_LT(cv::norm(cal.Tp - rig.calibration.Tp), 1e-12);
    // A realistic rig: 100-250 mm baseline, some lens distortion, noise on.
    EXPECT_GT(cv::norm(rig.projectorCentre()), 100);
    EXPECT_LT(cv::norm(rig.projectorCentre()), 250);
    EXPECT_NE(rig.calibration.kc[0], 0);
    EXPECT_TRUE(rig.radiometry.noise);
    EXPECT_GT(rig.radiometry.camera.readNoiseDn, 0);
}

TEST(SimFiles, RigRoundTrip) {
    VirtualRig rig = VirtualRig::loadDefault();
    rig.radiometry.camera.exposureMs = 8.5;
    rig.radiometry.projector.gamma = 1.8;
    rig.radiometry.seed = 1234;
    rig.radiometry.noise = false;
    const std::string dir = sl::test::makeTempDir("rig");
    rig.save(dir);
    const VirtualRig back = VirtualRig::load(dir);
    EXPECT_DOUBLE_EQ(back.radiometry.camera.exposureMs, 8.5);
    EXPECT_DOUBLE_EQ(back.radiometry.projector.gamma, 1.8);
    EXPECT_EQ(back.radiometry.seed, 1234u);
    EXPECT_FALSE(back.radiometry.noise);
    EXPECT_LT(cv::norm(back.calibration.Tp - rig.calibration.Tp), 1e-4);
    // The rig .yml alone also works (it names its calibration file).
    const VirtualRig viaYml = VirtualRig::load((fs::path(dir) / "rig.yml").string());
    EXPECT_DOUBLE_EQ(viaYml.radiometry.projector.gamma, 1.8);
}

TEST(SimFiles, ResourceDirFollowsEnvironment) {
    const std::string dir = sl::test::makeTempDir("res");
    setenv("SLSTUDIO_RESOURCES", dir.c_str(), 1);
    EXPECT_EQ(fs::path(defaultRigDir()), fs::path(dir) / "virtual");
    expectError([] { VirtualRig::loadDefault(); }, {"default_rig.yml", "not found"});
    unsetenv("SLSTUDIO_RESOURCES");
    EXPECT_NO_THROW(VirtualRig::loadDefault());
}

TEST(SimFiles, BadRigFilesGiveClearErrors) {
    const std::string dir = sl::test::makeTempDir("badrig");
    const std::string missing = dir + "/nope.yml";
    expectError([&] { VirtualRig::load(missing); }, {missing, "not found"});

    const std::string garbled = dir + "/garbled.yml";
    writeText(garbled, "%YAML:1.0\n---\ncamera: [ 1, 2\n  exposure_ms: {{{\n");
    expectError([&] { VirtualRig::load(garbled); }, {garbled});

    const std::string noCalib = dir + "/nocalib.yml";
    writeText(noCalib, "%YAML:1.0\n---\nambient: 0.1\n");
    expectError([&] { VirtualRig::load(noCalib); }, {noCalib, "calibration"});

    const std::string badValue = dir + "/bad.yml";
    writeText(badValue, "%YAML:1.0\n---\ncalibration: \"" + defaultRigDir() +
                            "/default_calibration.xml\"\ncamera:\n   exposure_ms: -3\n");
    expectError([&] { VirtualRig::load(badValue); }, {badValue, "exposure_ms"});

    const std::string badType = dir + "/badtype.yml";
    writeText(badType, "%YAML:1.0\n---\ncalibration: \"" + defaultRigDir() +
                           "/default_calibration.xml\"\nprojector:\n   gamma: \"high\"\n");
    expectError([&] { VirtualRig::load(badType); }, {badType, "gamma"});

    const std::string danglingCalib = dir + "/dangling.yml";
    writeText(danglingCalib, "%YAML:1.0\n---\ncalibration: \"missing.xml\"\n");
    expectError([&] { VirtualRig::load(danglingCalib); }, {"missing.xml"});
}

TEST(SimFiles, BadSceneFilesGiveClearErrors) {
    const std::string dir = sl::test::makeTempDir("badscene");
    const std::string missing = dir + "/nope.yml";
    expectError([&] { Scene::load(missing); }, {missing, "not found"});

    const std::string garbled = dir + "/garbled.yml";
    writeText(garbled, "%YAML:1.0\n---\nsurfaces: [ { type: plane, \n");
    expectError([&] { Scene::load(garbled); }, {garbled});

    const std::string empty = dir + "/empty.yml";
    writeText(empty, "%YAML:1.0\n---\nthings: 1\n");
    expectError([&] { Scene::load(empty); }, {empty, "surfaces"});

    const std::string unknown = dir + "/unknown.yml";
    writeText(unknown, "%YAML:1.0\n---\nsurfaces:\n   - { type: torus, position: [0, 0, 500] }\n");
    expectError([&] { Scene::load(unknown); }, {unknown, "torus"});

    const std::string noPos = dir + "/nopos.yml";
    writeText(noPos, "%YAML:1.0\n---\nsurfaces:\n   - { type: sphere, radius: 5 }\n");
    expectError([&] { Scene::load(noPos); }, {noPos, "position"});

    const std::string noMesh = dir + "/nomesh.yml";
    writeText(noMesh,
              "%YAML:1.0\n---\nsurfaces:\n   - { type: mesh, file: \"absent.ply\", "
              "position: [0, 0, 500] }\n");
    expectError([&] { Scene::load(noMesh); }, {noMesh, "absent.ply"});

    const std::string badMesh = dir + "/bad.ply";
    writeText(badMesh, "this is not a ply file\n");
    expectError([&] { Mesh::load(badMesh); }, {badMesh});

    const std::string badAlbedo = dir + "/albedo.yml";
    writeText(badAlbedo,
              "%YAML:1.0\n---\nsurfaces:\n   - { type: plane, position: [0, 0, 500], "
              "albedo: { type: checkerboard, rows: 3 } }\n");
    expectError([&] { Scene::load(badAlbedo); }, {badAlbedo, "albedo", "missing key"});
}

TEST(SimFiles, DefaultSceneLoadsItsMesh) {
    const Scene s = Scene::loadDefault();
    ASSERT_GE(s.surfaces.size(), 3u);
    int meshes = 0;
    for (const auto& surf : s.surfaces)
        if (surf.type == Surface::Type::Mesh) {
            ++meshes;
            ASSERT_TRUE(surf.mesh);
            EXPECT_GT(surf.mesh->triangles().size(), 10000u);
        }
    EXPECT_EQ(meshes, 1);
}

// The same tetrahedron as OBJ, ASCII STL and binary STL gives the same ray hits.
TEST(SimFiles, MeshFormatsAgree) {
    const std::string dir = sl::test::makeTempDir("mesh");
    const cv::Vec3d v[4] = {{0, 0, 0}, {50, 0, 0}, {0, 50, 0}, {0, 0, 50}};
    const int f[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    {
        std::ofstream obj(dir + "/t.obj");
        for (const auto& p : v) obj << "v " << p[0] << " " << p[1] << " " << p[2] << "\n";
        for (const auto& t : f)
            obj << "f " << t[0] + 1 << "/1 " << t[1] + 1 << " " << t[2] + 1 << "\n";
        std::ofstream stl(dir + "/a.stl");
        stl << "solid t\n";
        for (const auto& t : f) {
            stl << " facet normal 0 0 0\n  outer loop\n";
            for (int k : t)
                stl << "   vertex " << v[k][0] << " " << v[k][1] << " " << v[k][2] << "\n";
            stl << "  endloop\n endfacet\n";
        }
        stl << "endsolid t\n";
        std::ofstream bin(dir + "/b.stl", std::ios::binary);
        char header[80] = {};
        bin.write(header, 80);
        const std::uint32_t n = 4;
        bin.write(reinterpret_cast<const char*>(&n), 4);
        for (const auto& t : f) {
            float data[12] = {};
            for (int k = 0; k < 3; ++k)
                for (int c = 0; c < 3; ++c) data[3 + 3 * k + c] = static_cast<float>(v[t[k]][c]);
            bin.write(reinterpret_cast<const char*>(data), sizeof data);
            const std::uint16_t attr = 0;
            bin.write(reinterpret_cast<const char*>(&attr), 2);
        }
    }
    for (const char* name : {"t.obj", "a.stl", "b.stl"}) {
        const auto mesh = Mesh::load(dir + "/" + name);
        ASSERT_EQ(mesh->triangles().size(), 4u) << name;
        double t;
        cv::Vec3d n;
        // A ray along -x hits the slanted face x + y + z = 50 at x = 50 - 10 - 10.
        ASSERT_TRUE(mesh->intersect({100, 10, 10}, {-1, 0, 0}, 0, 1e9, t, n)) << name;
        EXPECT_NEAR(t, 70.0, 1e-9) << name;
        EXPECT_FALSE(mesh->intersect({100, 60, 60}, {-1, 0, 0}, 0, 1e9, t, n)) << name;
    }
    const std::string scene = dir + "/scene.yml";
    writeText(scene,
              "%YAML:1.0\n---\nsurfaces:\n   - { type: mesh, file: \"b.stl\", scale: 2, "
              "position: [0, 0, 500] }\n");
    const Scene s = Scene::load(scene);
    Hit h;
    ASSERT_TRUE(s.intersect({10, 10, 0}, {0, 0, 1}, 0, 1e9, h));
    EXPECT_NEAR(h.point[2], 500, 1e-9);  // the base face z = 0
    ASSERT_TRUE(s.intersect({10, 10, 1000}, {0, 0, -1}, 0, 1e9, h));
    EXPECT_NEAR(h.point[2], 500 + 100 - 20, 1e-9);  // scaled tetrahedron: x + y + z = 100
}

TEST(SimFiles, GroundTruthRoundTrip) {
    Scene sc = test::planeScene(600);
    sc.surfaces.push_back(Surface::sphere({0, 0, 450}, 40));
    const VirtualScanner s(test::noiseFreeRig(), sc);
    const std::string dir = sl::test::makeTempDir("gt");
    s.groundTruth().save(dir);
    const GroundTruth back = GroundTruth::load(dir);
    const GroundTruth& gt = s.groundTruth();
    EXPECT_EQ(cv::norm(back.mask, gt.mask, cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(back.shadow, gt.shadow, cv::NORM_INF), 0);
    cv::Mat a = back.depth.clone(), b = gt.depth.clone();
    cv::patchNaNs(a, -1);
    cv::patchNaNs(b, -1);
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0);
    cv::Mat xa = back.xyz.clone(), xb = gt.xyz.clone();
    cv::patchNaNs(xa, -1);
    cv::patchNaNs(xb, -1);
    EXPECT_EQ(cv::norm(xa, xb, cv::NORM_INF), 0);  // exact: float TIFF must be lossless
    a = back.up.clone();
    b = gt.up.clone();
    cv::patchNaNs(a, -1);
    cv::patchNaNs(b, -1);
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0);
    fs::remove(fs::path(dir) / "depth.tiff");
    expectError([&] { GroundTruth::load(dir); }, {"depth.tiff"});
}
