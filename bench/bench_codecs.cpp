// Decode and decode+triangulate benchmarks for every registered codec at the example camera
// resolution (1688x1352), single-threaded and with all cores.
//
// Codecs with real example captures (PhaseShift2x3: skull_2x3, GrayCode: skull_gray) use them;
// every other codec gets frames rendered from its own patterns through a smooth synthetic
// camera-to-projector mapping with mild noise, so new codecs are benchmarked automatically.
// Gamma2.2/… decodes frames rendered through a projector response v^2.2, which sends the codecs
// that measure it down their corrected paths.
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>

#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "core/calibration/calibration_data.h"
#include "core/codec/codec.h"
#include "core/io/frame_sequence_io.h"
#include "core/triangulation/triangulator.h"
#include "core/util/memory.h"

namespace {

std::string exampleDir() {
    const char* env = std::getenv("SLSTUDIO_DATA");
    return std::string(env && *env ? env : SLSTUDIO_DATA_DIR) + "/slstudio-example";
}

sl::CalibrationData calibration() {
    const std::string path = exampleDir() + "/calibration/calibration.xml";
    if (std::filesystem::exists(path)) return sl::CalibrationData::load(path);
    // Without the example data: a rig of the same geometry class.
    sl::CalibrationData c;
    c.Kc = {2195, 0, 843.5, 0, 2195, 675.5, 0, 0, 1};
    c.Kp = {2600, 0, 866, 0, 2600, 1109, 0, 0, 1};
    c.Rp = {0.9644, -0.1203, 0.2355, 0.1534, 0.9799, -0.1276, -0.2154, 0.1592, 0.9635};
    c.Tp = {-145.3, -36.5, 67.9};
    c.frameWidth = 1688;
    c.frameHeight = 1352;
    c.screenResX = 1824;
    c.screenResY = 1140;
    return c;
}

// Frames of a gently curved surface seen through the benchmark calibration, so that column and
// row codes are consistent with it and "both" triangulates like a real capture: each camera
// pixel's ray meets the surface z = 450 + 40·sin(x/150)·cos(y/120) mm, and the point is
// projected into the projector with its distortion.
sl::FrameSequence synthesize(const sl::Encoder& enc, const sl::CalibrationData& cal, double gamma = 1.0) {
    const cv::Size cam = cal.frameSize();
    std::vector<cv::Point2f> pix;
    pix.reserve(cam.area());
    for (int y = 0; y < cam.height; ++y)
        for (int x = 0; x < cam.width; ++x) pix.emplace_back(float(x), float(y));
    std::vector<cv::Point2f> rays;
    cv::undistortPoints(pix, rays, cal.Kc, cal.kc);
    std::vector<cv::Point3f> pts(rays.size());
    for (size_t i = 0; i < rays.size(); ++i) {
        double z = 450;
        for (int it = 0; it < 4; ++it)  // fixed point on the surface height along the ray
            z = 450 + 40 * std::sin(rays[i].x * z / 150) * std::cos(rays[i].y * z / 120);
        pts[i] = cv::Point3f(float(rays[i].x * z), float(rays[i].y * z), float(z));
    }
    std::vector<cv::Point2f> proj;
    cv::Mat rvec;
    cv::Rodrigues(cv::Mat(cal.Rp), rvec);
    cv::projectPoints(pts, rvec, cv::Mat(cal.Tp), cal.Kp, cal.kp, proj);
    cv::Mat mapx(cam, CV_32F), mapy(cam, CV_32F);
    for (int y = 0; y < cam.height; ++y)
        for (int x = 0; x < cam.width; ++x) {
            const cv::Point2f& q = proj[size_t(y) * cam.width + x];
            mapx.at<float>(y, x) = q.x;
            mapy.at<float>(y, x) = q.y;
        }
    std::mt19937 rng(7);
    sl::FrameSequence frames;
    for (int k = 0; k < enc.numPatterns(); ++k) {
        cv::Mat f, p = enc.fullPattern(k);
        if (gamma != 1.0) {  // projector response v^gamma
            p.convertTo(p, CV_32F, 1.0 / 255);
            cv::pow(p, gamma, p);
            p.convertTo(p, CV_8U, 255.0);
        }
        cv::remap(p, f, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
        cv::Mat noise(cam, CV_8S);
        cv::randn(noise, 0, 2);
        cv::Mat g;
        f.convertTo(g, CV_16S, 0.7, 20);
        cv::add(g, noise, g, cv::noArray(), CV_16S);
        g.convertTo(f, CV_8U);
        frames.push_back(f);
    }
    return frames;
}

struct Fixture {
    sl::CalibrationData cal = calibration();
    std::unique_ptr<sl::Triangulator> tri;
    std::map<std::string, sl::FrameSequence> cache;

    const sl::FrameSequence& frames(const std::string& codec, sl::CodecDir dir, double gamma = 1.0) {
        const std::string key = codec + "/" + sl::toString(dir) + "/" + std::to_string(gamma);
        auto it = cache.find(key);
        if (it != cache.end()) return it->second;
        const std::string ex = exampleDir();
        sl::FrameSequence f;
        if (gamma != 1.0)
            f = synthesize(*sl::CodecRegistry::instance().createEncoder(codec, {cal.screenResX, cal.screenResY, dir}),
                           cal, gamma);
        else if (dir == sl::CodecDir::Horizontal && codec == "PhaseShift2x3" &&
            std::filesystem::exists(ex + "/skull_2x3"))
            f = sl::readFrameSequence(ex + "/skull_2x3");
        else if (dir == sl::CodecDir::Horizontal && codec == "GrayCode" &&
                 std::filesystem::exists(ex + "/skull_gray"))
            f = sl::readFrameSequence(ex + "/skull_gray");
        else
            f = synthesize(*sl::CodecRegistry::instance().createEncoder(
                               codec, {cal.screenResX, cal.screenResY, dir}),
                           cal);
        return cache.emplace(key, std::move(f)).first->second;
    }
};

Fixture& fixture() {
    static Fixture f;
    if (!f.tri) f.tri = std::make_unique<sl::Triangulator>(f.cal);
    return f;
}

void run(benchmark::State& state, const std::string& codec, sl::CodecDir dir, bool triangulate,
         int threads, double gamma = 1.0) {
    cv::setNumThreads(threads);
    Fixture& fx = fixture();
    auto dec = sl::CodecRegistry::instance().createDecoder(
        codec, {fx.cal.screenResX, fx.cal.screenResY, dir});
    const sl::FrameSequence& frames = fx.frames(codec, dir, gamma);
    sl::PointCloud cloud;
    for (auto _ : state) {
        sl::DecodedMaps maps = dec->decode(frames);
        if (triangulate) fx.tri->triangulate(maps, cloud);
        benchmark::DoNotOptimize(maps.mask.data);
    }
    state.counters["valid_%"] = triangulate ? 100.0 * cloud.countValid() / fx.cal.frameSize().area() : 0;
    cv::setNumThreads(-1);
}

// Triangulation alone, without and with projector-distortion correction: the skull's
// PhaseShift2x3 maps (13 % of the pixels valid, an object before a dark background) and the
// synthetic surface's PhaseShiftNStep maps (69 % valid; both directions: 50 %).
void triangulateOnly(benchmark::State& state, const std::string& codec, sl::CodecDir dir, bool correct,
                     int threads) {
    cv::setNumThreads(threads);
    Fixture& fx = fixture();
    auto dec = sl::CodecRegistry::instance().createDecoder(codec, {fx.cal.screenResX, fx.cal.screenResY, dir});
    const sl::DecodedMaps maps = dec->decode(fx.frames(codec, dir));
    sl::TriangulatorOptions opt;
    opt.correctProjectorDistortion = correct;
    const sl::Triangulator tri(fx.cal, opt);
    sl::PointCloud cloud;
    for (auto _ : state) {
        tri.triangulate(maps, cloud);
        benchmark::DoNotOptimize(cloud.xyz.data);
    }
    cv::setNumThreads(-1);
}

}  // namespace

int main(int argc, char** argv) {
    sl::keepFreedImageMemory();  // as the app and the CLI do
    const int cores = cv::getNumberOfCPUs();
    for (const auto& name : sl::CodecRegistry::instance().names()) {
        const sl::CodecInfo* info = sl::CodecRegistry::instance().find(name);
        for (sl::CodecDir dir : {sl::CodecDir::Horizontal, sl::CodecDir::Both}) {
            if (!info->supports(dir)) continue;
            for (bool tri : {false, true})
                for (int threads : {1, cores}) {
                    const std::string label = name + "/" + sl::toString(dir) +
                                              (tri ? "/decode+triangulate" : "/decode") +
                                              "/threads:" + std::to_string(threads);
                    benchmark::RegisterBenchmark(label.c_str(), [=](benchmark::State& s) {
                        run(s, name, dir, tri, threads);
                    })->Unit(benchmark::kMillisecond)->UseRealTime();
                }
        }
    }
    // The corrected paths of the codecs that measure an uncompensated projector gamma, at 2.2.
    for (const char* name : {"PhaseShift2x3", "PhaseShiftN", "PhaseShiftNStep", "PhaseShiftModulated",
                             "PhaseShiftMicro", "PhaseShiftDescatter"}) {
        if (!sl::CodecRegistry::instance().find(name)) continue;
        const std::string label = std::string("Gamma2.2/") + name + "/h/decode/threads:1";
        benchmark::RegisterBenchmark(label.c_str(), [=](benchmark::State& s) {
            run(s, name, sl::CodecDir::Horizontal, false, 1, 2.2);
        })->Unit(benchmark::kMillisecond)->UseRealTime();
    }
    const std::pair<const char*, sl::CodecDir> triCases[] = {{"PhaseShift2x3", sl::CodecDir::Horizontal},
                                                             {"PhaseShiftNStep", sl::CodecDir::Horizontal},
                                                             {"PhaseShiftNStep", sl::CodecDir::Vertical},
                                                             {"PhaseShiftNStep", sl::CodecDir::Both}};
    for (const auto& [codec, dir] : triCases)
        for (bool correct : {false, true})
            for (int threads : {1, cores}) {
                const std::string label = std::string("Triangulate/") + codec + "/" + sl::toString(dir) + "/" +
                                          (correct ? "projector-distortion" : "plain") +
                                          "/threads:" + std::to_string(threads);
                benchmark::RegisterBenchmark(label.c_str(), [=](benchmark::State& s) {
                    triangulateOnly(s, codec, dir, correct, threads);
                })->Unit(benchmark::kMillisecond)->UseRealTime();
            }
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
