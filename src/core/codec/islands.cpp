#include "core/codec/islands.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "core/util/simd_dispatch.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace sl::kernels {
namespace {

// Horizontal links of one row: h[x] = 1 where pixels x and x + 1 (x < n − 1) are valid and
// their coordinates within maxStep; a NaN coordinate links nothing.
SL_SIMD_INLINE void linkRowBody(const float* __restrict c, const uchar* __restrict m, int n, float maxStep,
                                uchar* __restrict h) {
    for (int x = 0; x + 1 < n; ++x) {
        const float d = std::fabs(c[x + 1] - c[x]);
        h[x] = static_cast<uchar>((d <= maxStep) & (m[x] != 0) & (m[x + 1] != 0));
    }
}
SL_SIMD_DISPATCH(void, linkRow, (const float* c, const uchar* m, int n, float maxStep, uchar* h),
                 (c, m, n, maxStep, h))

// Two vertically adjacent rows (coordinates and masks, the lower one first) and the step limit.
struct RowPair {
    const float *c, *cAbove;
    const uchar *m, *mAbove;
    float maxStep;
    // Whether some pixel of [lo, hi) links to the one above; the first one usually does.
    bool linked(int lo, int hi) const {
        for (int x = lo; x < hi; ++x)
            if (m[x] && mAbove[x] && std::fabs(c[x] - cAbove[x]) <= maxStep) return true;
        return false;
    }
};
RowPair pairOf(const cv::Mat& coord, const cv::Mat& mask, int y, float maxStep) {
    return {coord.ptr<float>(y), coord.ptr<float>(y - 1), mask.ptr<uchar>(y), mask.ptr<uchar>(y - 1), maxStep};
}

// The first index in [x, end) whose byte is non-zero (end if none), 16 bytes per step.
int nextNonZero(const uchar* p, int x, int end) {
#if defined(__SSE2__)
    const __m128i zero = _mm_setzero_si128();
    for (; x + 16 <= end; x += 16) {
        const int z = _mm_movemask_epi8(_mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + x)), zero));
        if (z != 0xffff) return x + __builtin_ctz(~z & 0xffff);
    }
#endif
    while (x < end && p[x] == 0) ++x;
    return x;
}
// The first index in [x, end) whose byte is zero (end if none), 16 bytes per step.
int nextZero(const uchar* p, int x, int end) {
#if defined(__SSE2__)
    const __m128i zero = _mm_setzero_si128();
    for (; x + 16 <= end; x += 16) {
        const int z = _mm_movemask_epi8(_mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + x)), zero));
        if (z != 0) return x + __builtin_ctz(z);
    }
#endif
    while (x < end && p[x] != 0) ++x;
    return x;
}

// Runs with a union-find over them, by size with path halving.
struct RunSet {
    std::vector<int32_t> x0, x1, parent, size;
    int32_t find(int32_t i) {
        while (parent[i] != i) {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        return i;
    }
    void unite(int32_t a, int32_t b) {
        a = find(a), b = find(b);
        if (a == b) return;
        if (size[a] < size[b]) std::swap(a, b);
        parent[b] = a;
        size[a] += size[b];
    }
    // The runs of one row from its validity and horizontal links.
    void addRuns(const uchar* m, const uchar* h, int w) {
        for (int x = nextNonZero(m, 0, w); x < w; x = nextNonZero(m, x, w)) {
            // A run: pixel x and every pixel after it linked to its left neighbour.
            const int32_t e = nextZero(h, x, w - 1) + 1, id = static_cast<int32_t>(x0.size());
            x0.push_back(x), x1.push_back(e), parent.push_back(id), size.push_back(e - x);
            x = e;
        }
    }
    // Joins the runs [a, aEnd) of a row to the runs [b, bEnd) of the row above wherever a
    // vertical link connects them. Both lists are in x order.
    void joinRows(int32_t a, int32_t aEnd, int32_t b, int32_t bEnd, const RowPair& rows) {
        for (int32_t i = a, p = b; i < aEnd; ++i) {
            while (p < bEnd && x1[p] <= x0[i]) ++p;
            for (int32_t q = p; q < bEnd && x0[q] < x1[i]; ++q)
                if (find(i) != find(q) && rows.linked(std::max(x0[i], x0[q]), std::min(x1[i], x1[q])))
                    unite(i, q);
        }
    }
};

}  // namespace

struct IslandFilter::Stripe {
    int first = -1, last = -1;
    RunSet runs;
    std::vector<int32_t> rowStart;  // per row of the stripe, its first run; then the end
    std::vector<uchar> h;           // horizontal links of the current row
};

IslandFilter::IslandFilter(const cv::Mat& coord, cv::Mat& mask, float maxStep, int minArea)
    : coord_(coord), mask_(mask), maxStep_(maxStep), minArea_(minArea), stripes_(coord.rows) {
    CV_Assert(coord.type() == CV_32F && mask.type() == CV_8U && coord.size() == mask.size());
}

IslandFilter::~IslandFilter() = default;

void IslandFilter::addRow(int stripe, int y) {
    std::unique_ptr<Stripe>& slot = stripes_.at(stripe);
    if (!slot) slot = std::make_unique<Stripe>();
    Stripe& s = *slot;
    const int w = coord_.cols;
    if (s.first < 0) {
        s.first = y;
        s.h.resize(w);
    }
    CV_Assert(y == s.first + static_cast<int>(s.rowStart.size()));
    s.last = y;
    const bool above = y > s.first;
    linkRow(coord_.ptr<float>(y), mask_.ptr<uchar>(y), w, maxStep_, s.h.data());
    const int32_t start = static_cast<int32_t>(s.runs.x0.size());
    s.rowStart.push_back(start);
    s.runs.addRuns(mask_.ptr<uchar>(y), s.h.data(), w);
    if (above)
        s.runs.joinRows(start, static_cast<int32_t>(s.runs.x0.size()), s.rowStart[s.rowStart.size() - 2], start,
                        pairOf(coord_, mask_, y, maxStep_));
}

void IslandFilter::finish() {
    const int w = coord_.cols, rows = coord_.rows;
    if (w == 0 || rows == 0) return;
    // All stripes' runs in one set, in row order, with every row's first run.
    RunSet all;
    std::vector<int32_t> rowStart(rows + 1, -1);
    int prevLast = -2;
    for (int y0 = 0; y0 < rows; ++y0) {
        if (!stripes_[y0]) continue;
        Stripe& s = *stripes_[y0];
        const int32_t offset = static_cast<int32_t>(all.x0.size());
        s.rowStart.push_back(static_cast<int32_t>(s.runs.x0.size()));
        for (int i = 0; i + 1 < static_cast<int>(s.rowStart.size()); ++i) rowStart[s.first + i] = offset + s.rowStart[i];
        all.x0.insert(all.x0.end(), s.runs.x0.begin(), s.runs.x0.end());
        all.x1.insert(all.x1.end(), s.runs.x1.begin(), s.runs.x1.end());
        all.size.insert(all.size.end(), s.runs.size.begin(), s.runs.size.end());
        for (int32_t p : s.runs.parent) all.parent.push_back(p + offset);
        const int32_t end = static_cast<int32_t>(all.x0.size());
        rowStart[s.last + 1] = end;
        // The stripe's first row against the previous stripe's last row.
        if (prevLast == s.first - 1)
            all.joinRows(rowStart[s.first], rowStart[s.first + 1], rowStart[s.first - 1], rowStart[s.first],
                         pairOf(coord_, mask_, s.first, maxStep_));
        prevLast = s.last;
        y0 = s.last;
        stripes_[s.first].reset();
    }
    for (int y = 0; y < rows; ++y) {
        if (rowStart[y] < 0) continue;
        uchar* m = mask_.ptr<uchar>(y);
        for (int32_t i = rowStart[y]; i < rowStart[y + 1]; ++i)
            if (all.size[all.find(i)] < minArea_)
                std::memset(m + all.x0[i], 0, static_cast<size_t>(all.x1[i] - all.x0[i]));
    }
}

void removeSmallIslands(const cv::Mat& coord, cv::Mat& mask, float maxStep, int minArea) {
    IslandFilter f(coord, mask, maxStep, minArea);
    for (int y = 0; y < coord.rows; ++y) f.addRow(0, y);
    f.finish();
}

}  // namespace sl::kernels
