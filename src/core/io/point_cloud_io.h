// Point-cloud export through PCL: PLY (binary, with colour, finite points only) and PCD
// (binary or ASCII, organised, NaN kept). Every file is written to a temporary name in the
// target folder and renamed into place, so a failure never leaves a partial file.
#pragma once

#include <functional>
#include <string>

#include "core/triangulation/triangulator.h"

namespace sl {

enum class CloudFormat { Auto, Ply, PcdBinary, PcdAscii };

// Writes `cloud` to `path`; Auto picks the format from the extension (.ply, .pcd = binary).
// Throws CloudIoError naming the file.
void writePointCloud(const std::string& path, const PointCloud& cloud,
                     CloudFormat format = CloudFormat::Auto);

// Reads a PLY or PCD file written by writePointCloud (or any XYZ[RGB] cloud). An organised PCD
// keeps its grid; a PLY comes back as one row of finite points. Throws CloudIoError.
PointCloud readPointCloud(const std::string& path);

// Writes `bytes` to `path` atomically with `writer`, which receives the temporary path.
// Throws CloudIoError / rethrows writer errors after removing the temporary file.
void writeFileAtomically(const std::string& path,
                         const std::function<void(const std::string& tmpPath)>& writer);

}  // namespace sl
