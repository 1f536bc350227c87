// Frame-sequence folders (spec §4.1, §3.1): `frameSeq_XX.{bmp,png,...}` and
// `seq_*/patternFrames_*.png`, natural (numeric-aware) order.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/codec/codec.h"

namespace sl {

// Sorts strings so that embedded numbers compare by value ("f2" < "f10").
bool naturalLess(const std::string& a, const std::string& b);

// The frame files of one sequence folder, naturally sorted: `frameSeq_*` or `patternFrames_*`
// images (bmp, png, tif, tiff, pgm, jpg). Throws FrameError if the folder does not exist or
// holds no frames.
std::vector<std::string> listFrameFiles(const std::string& dir);

// Reads a sequence folder. Every frame must be an 8-bit single-channel image (a 3-channel
// image whose channels are equal is accepted as grey) of one size. Throws FrameError naming
// the file and the problem.
FrameSequence readFrameSequence(const std::string& dir);

// Sub-folders of `dir` that hold sequences (`seq_*`, `calseq*`, or any folder with frames),
// naturally sorted; if `dir` itself holds frames, just `dir`.
std::vector<std::string> listSequenceFolders(const std::string& dir);

// Writes `frameSeq_00.bmp ...` into `dir` (created if needed). Throws FrameError.
void writeFrameSequence(const std::string& dir, const FrameSequence& frames,
                        const std::string& prefix = "frameSeq_", const std::string& ext = ".bmp");

// Throws FrameError (naming `source`) unless `frames` has `expectedCount` frames of
// `expectedSize` (skip the size check with an empty size).
void checkFrameSequence(const FrameSequence& frames, int expectedCount, cv::Size expectedSize,
                        const std::string& source);

}  // namespace sl
