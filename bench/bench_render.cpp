// Virtual scanner speed: one 1280x1024 camera frame of the default scene for a projector
// pattern (sample + shade + noise + quantise), with all cores and with one; the one-off
// per-scene geometry precomputation; and a whole PhaseShift2x3 sequence.
#include <benchmark/benchmark.h>

#include <memory>
#include <opencv2/core/utility.hpp>

#include "core/sim/virtual_scanner.h"

namespace {

const sl::sim::VirtualScanner& scanner() {
    static const auto s =
        std::make_unique<sl::sim::VirtualScanner>(sl::sim::VirtualScanner::loadDefault());
    return *s;
}

cv::Mat finePattern(cv::Size screen) {
    cv::Mat p(1, screen.width, CV_8U);
    for (int c = 0; c < screen.width; ++c)
        p.at<uchar>(c) = cv::saturate_cast<uchar>(127.5 + 127.5 * std::cos(2 * CV_PI * c / 80.0));
    cv::Mat full;
    cv::repeat(p, screen.height, 1, full);
    return full;
}

void renderFrame(benchmark::State& state, int threads, bool noise, double defocus) {
    const int saved = cv::getNumThreads();
    cv::setNumThreads(threads);
    const auto& s = scanner();
    sl::sim::CameraRadiometry cam = s.rig().radiometry.camera;
    cam.defocusSigmaPx = defocus;
    sl::sim::VirtualScanner& mut = const_cast<sl::sim::VirtualScanner&>(s);
    mut.setNoise(noise);
    const cv::Mat pattern = finePattern(s.projectorSize());
    cv::Mat out;
    std::uint64_t k = 0;
    for (auto _ : state) {
        s.render(pattern, k++, cam, out);
        benchmark::DoNotOptimize(out.data);
    }
    mut.setNoise(true);
    cv::setNumThreads(saved);
    state.counters["Mpx/s"] =
        benchmark::Counter(double(out.total()) * state.iterations(), benchmark::Counter::kIsRate,
                           benchmark::Counter::kIs1000);
}

void BM_RenderFrame(benchmark::State& st) {
    renderFrame(st, cv::getNumberOfCPUs(), true, 0);
}
void BM_RenderFrame_1Thread(benchmark::State& st) {
    renderFrame(st, 1, true, 0);
}
void BM_RenderFrame_NoNoise(benchmark::State& st) {
    renderFrame(st, cv::getNumberOfCPUs(), false, 0);
}
void BM_RenderFrame_Defocus(benchmark::State& st) {
    renderFrame(st, cv::getNumberOfCPUs(), true, 0.7);
}

void BM_RenderSequence_PhaseShift2x3(benchmark::State& state) {
    const auto& s = scanner();
    for (auto _ : state) {
        auto frames = s.renderSequence("PhaseShift2x3", sl::CodecDir::Horizontal);
        benchmark::DoNotOptimize(frames.data());
    }
}

void BM_PrecomputeDefaultScene(benchmark::State& state) {
    const sl::sim::VirtualRig rig = sl::sim::VirtualRig::loadDefault();
    const sl::sim::Scene scene = sl::sim::Scene::loadDefault();
    for (auto _ : state) {
        sl::sim::VirtualScanner s(rig, scene);
        benchmark::DoNotOptimize(&s);
    }
}

}  // namespace

BENCHMARK(BM_RenderFrame)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_RenderFrame_1Thread)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderFrame_NoNoise)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderFrame_Defocus)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderSequence_PhaseShift2x3)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PrecomputeDefaultScene)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

BENCHMARK_MAIN();
