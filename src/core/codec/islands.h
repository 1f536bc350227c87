// Removal of small islands from a decoded coordinate map, the last line of defence of the
// multi-frequency codecs against gross errors. A pixel whose period or frequency choice failed
// (typically where defocus mixes two surfaces at a depth edge) decodes a coordinate one or more
// periods away from its neighbours; the checks of a decoder see each pixel alone and let a few
// such pixels through, and each becomes a point far off the surface. Together they form small
// regions that no surface continues: 4-connected valid pixels whose coordinates differ from
// their neighbours by at most `maxStep` are one region, and regions of fewer than `minArea`
// pixels are masked. A region of a real surface is as large as the surface's image, so only
// specks go (the speckle filter of stereo matching, on projector coordinates).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

namespace sl::kernels {

// The codecs' minimum area: a 6 x 6 patch. The specks that defocus leaves are up to about 30
// pixels (PhaseShiftMicro's through a 1.5 px blur); a real surface smaller than this in the
// image is below what a structured-light decode resolves anyway.
inline constexpr int kMinIslandArea = 36;

// The filter fused into a decoder's row loop, so that each row is labelled while it is still in
// the cache: horizontal runs of linked pixels, joined to the runs above by a union-find over
// runs. Rows are added per stripe of kernels::forRows, in order, each once its coordinate and
// mask are final; stripes may run in parallel. finish() then joins the stripes and masks the
// small regions.
class IslandFilter {
public:
    // coord: CV_32F and mask: CV_8U maps of one size, which addRow reads and finish changes.
    IslandFilter(const cv::Mat& coord, cv::Mat& mask, float maxStep, int minArea);
    ~IslandFilter();
    IslandFilter(const IslandFilter&) = delete;
    IslandFilter& operator=(const IslandFilter&) = delete;

    // Row y of the stripe starting at row `stripe` (rows stripe, stripe + 1, ... in order).
    void addRow(int stripe, int y);
    // Joins the stripes and masks the pixels of regions smaller than the minimum area.
    void finish();

private:
    struct Stripe;
    const cv::Mat& coord_;
    cv::Mat& mask_;
    float maxStep_;
    int minArea_;
    std::vector<std::unique_ptr<Stripe>> stripes_;  // indexed by their first row
};

// The filter over a whole map at once (one stripe).
void removeSmallIslands(const cv::Mat& coord, cv::Mat& mask, float maxStep, int minArea);

}  // namespace sl::kernels
