// Calibration targets: checkerboards and (a)symmetric circle grids, and their detection in a
// shading image. The ordering of detected points is explicit and fixed (see TargetDetection),
// so rows and columns can never be paired with the wrong object points.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace sl {

enum class TargetType { Checkerboard, Circles, AsymmetricCircles };

// "checkerboard" (also "checkers", "chessboard"), "circles", "acircles"; throws
// CalibrationError for anything else.
TargetType parseTargetType(const std::string& text);
std::string toString(TargetType t);  // "checkerboard", "circles", "acircles"

// The physical board.
//  * Checkerboard: `rows` x `cols` *inner* corners, `spacing` = square size.
//  * Circles: `rows` x `cols` circles, `spacing` = centre-to-centre pitch.
//  * AsymmetricCircles (OpenCV layout): `rows` rows of `cols` circles, odd rows shifted by
//    half a pitch; circle (r, c) sits at ((2c + r mod 2)·spacing, r·spacing), i.e. `spacing`
//    is the row-to-row distance and half the pitch within a row.
struct TargetSpec {
    TargetType type = TargetType::Checkerboard;
    int rows = 9;
    int cols = 13;
    double spacing = 10.0;  // mm
    // Circle grids: accept a partially visible grid (at least minPartialPoints circles on at
    // least 3 rows and 3 columns of the lattice) when the full grid is not found.
    bool allowPartial = true;
    int minPartialPoints = 12;
    // Checkerboards: OpenCV's sector-based detector (findChessboardCornersSB) first, then the
    // classic detector with cornerSubPix as the fallback. When false, only the classic one.
    bool sectorDetector = true;

    // Throws CalibrationError for non-positive sizes or a grid too small to calibrate with.
    void validate() const;
    // Board-frame position (z = 0) of lattice node (row, col), see the layout above.
    cv::Point3f objectPoint(int row, int col) const;
    std::string describe() const;  // "checkerboard 9x13 inner corners, 10 mm"
};

// Result of a detection.
//
// Ordering: points are listed row by row. Point k has grid index (row[k], col[k]) and object
// point spec.objectPoint(row[k], col[k]); for a complete grid k = row·cols + col. Among the
// orderings the board's symmetry allows (180° turns; for square grids also 90° turns), the
// one is chosen whose column direction points most nearly along the image +x axis and whose
// board normal (x × y) points away from the camera. For a partially visible circle grid the
// indices start at the first visible row/column and the object frame is lattice-aligned.
struct TargetDetection {
    bool found = false;
    bool partial = false;      // a partial circle grid
    bool swapped = false;      // only found with rows and cols exchanged (see message)
    std::vector<cv::Point2f> imagePoints;
    std::vector<cv::Point3f> objectPoints;
    std::vector<int> row, col;
    std::string message;       // why it failed, or notes (swapped, partial)
};

// Detects the target in an 8-bit shading image. Never throws for a missing board: returns
// found = false with a message.
TargetDetection detectTarget(const cv::Mat& shading, const TargetSpec& spec);

}  // namespace sl
