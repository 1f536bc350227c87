#include "core/io/point_cloud_io.h"

#include <atomic>
#include <cmath>
#include <filesystem>
#include <limits>

#include <unistd.h>

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "core/error.h"

namespace fs = std::filesystem;

namespace sl {

namespace {

std::string lowerExtension(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return ext;
}

pcl::PointXYZRGB toPcl(const cv::Vec3f& p, uchar g) {
    pcl::PointXYZRGB q;
    q.x = p[0];
    q.y = p[1];
    q.z = p[2];
    q.r = q.g = q.b = g;
    return q;
}

}  // namespace

void writeFileAtomically(const std::string& path,
                         const std::function<void(const std::string& tmpPath)>& writer) {
    static std::atomic<int> counter{0};
    const fs::path target(path);
    fs::path dir = target.parent_path();
    if (dir.empty()) dir = ".";
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        throw CloudIoError("cannot write '" + path + "': folder '" + dir.string() +
                           "' does not exist");
    // Same folder (so the rename is atomic), same extension (writers that pick the format by
    // extension still work), hidden name.
    const fs::path tmp = dir / ("." + target.stem().string() + ".tmp-" +
                                std::to_string(::getpid()) + "-" + std::to_string(counter++) +
                                target.extension().string());
    try {
        writer(tmp.string());
    } catch (...) {
        fs::remove(tmp, ec);
        throw;
    }
    if (!fs::exists(tmp, ec))
        throw CloudIoError("cannot write '" + path + "': the writer produced no file");
    fs::rename(tmp, target, ec);
    if (ec) {
        fs::remove(tmp, ec);
        throw CloudIoError("cannot write '" + path + "': rename failed");
    }
}

void writePointCloud(const std::string& path, const PointCloud& cloud, CloudFormat format) {
    if (cloud.xyz.empty() || cloud.xyz.type() != CV_32FC3)
        throw CloudIoError("cannot write '" + path + "': the point cloud is empty");
    if (format == CloudFormat::Auto) {
        const std::string ext = lowerExtension(path);
        if (ext == ".ply")
            format = CloudFormat::Ply;
        else if (ext == ".pcd")
            format = CloudFormat::PcdBinary;
        else
            throw CloudIoError("cannot write '" + path +
                               "': unknown point-cloud extension (use .ply or .pcd)");
    }
    const int w = cloud.xyz.cols, h = cloud.xyz.rows;
    const bool haveShading = cloud.shading.size() == cloud.xyz.size() &&
                             cloud.shading.type() == CV_8U;
    pcl::PointCloud<pcl::PointXYZRGB> pc;
    if (format == CloudFormat::Ply) {
        // Only finite points: PLY has no notion of an invalid vertex.
        pc.reserve(static_cast<size_t>(w) * h);
        for (int y = 0; y < h; ++y) {
            const cv::Vec3f* p = cloud.xyz.ptr<cv::Vec3f>(y);
            const uchar* s = haveShading ? cloud.shading.ptr<uchar>(y) : nullptr;
            for (int x = 0; x < w; ++x)
                if (std::isfinite(p[x][0]) && std::isfinite(p[x][1]) && std::isfinite(p[x][2]))
                    pc.push_back(toPcl(p[x], s ? s[x] : 255));
        }
        pc.width = static_cast<uint32_t>(pc.size());
        pc.height = 1;
        pc.is_dense = true;
        if (pc.empty())
            throw CloudIoError("cannot write '" + path + "': the cloud has no valid points");
    } else {
        pc.resize(static_cast<size_t>(w) * h);
        pc.width = w;
        pc.height = h;
        pc.is_dense = false;
        for (int y = 0; y < h; ++y) {
            const cv::Vec3f* p = cloud.xyz.ptr<cv::Vec3f>(y);
            const uchar* s = haveShading ? cloud.shading.ptr<uchar>(y) : nullptr;
            for (int x = 0; x < w; ++x) pc[static_cast<size_t>(y) * w + x] = toPcl(p[x], s ? s[x] : 255);
        }
    }
    writeFileAtomically(path, [&](const std::string& tmp) {
        int rc = -1;
        try {
            if (format == CloudFormat::Ply) {
                pcl::PLYWriter writer;
                rc = writer.write(tmp, pc, /*binary=*/true, /*use_camera=*/false);
            } else {
                pcl::PCDWriter writer;
                rc = writer.write(tmp, pc, /*binary=*/format == CloudFormat::PcdBinary);
            }
        } catch (const std::exception& e) {
            throw CloudIoError("cannot write '" + path + "': " + e.what());
        }
        if (rc != 0) throw CloudIoError("cannot write '" + path + "': the PCL writer failed");
    });
}

PointCloud readPointCloud(const std::string& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw CloudIoError("point cloud '" + path + "' does not exist");
    pcl::PointCloud<pcl::PointXYZRGB> pc;
    const std::string ext = lowerExtension(path);
    int rc = -1;
    try {
        if (ext == ".pcd")
            rc = pcl::io::loadPCDFile(path, pc);
        else if (ext == ".ply")
            rc = pcl::io::loadPLYFile(path, pc);
        else
            throw CloudIoError("point cloud '" + path + "': unknown extension (use .ply or .pcd)");
    } catch (const CloudIoError&) {
        throw;
    } catch (const std::exception& e) {
        throw CloudIoError("point cloud '" + path + "' cannot be read: " + e.what());
    }
    if (rc < 0) throw CloudIoError("point cloud '" + path + "' cannot be read");
    const int w = static_cast<int>(pc.width), h = static_cast<int>(pc.height);
    PointCloud out;
    out.xyz.create(h, w, CV_32FC3);
    out.shading.create(h, w, CV_8U);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const auto& p = pc[static_cast<size_t>(y) * w + x];
            out.xyz.at<cv::Vec3f>(y, x) = cv::Vec3f(p.x, p.y, p.z);
            out.shading.at<uchar>(y, x) = p.r;
        }
    return out;
}

}  // namespace sl
