#include "core/io/frame_sequence_io.h"

#include <algorithm>
#include <cctype>
#include <filesystem>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace fs = std::filesystem;

namespace sl {

bool naturalLess(const std::string& a, const std::string& b) {
    size_t i = 0, j = 0;
    while (i < a.size() && j < b.size()) {
        const bool da = std::isdigit(static_cast<unsigned char>(a[i]));
        const bool db = std::isdigit(static_cast<unsigned char>(b[j]));
        if (da && db) {
            size_t ie = i, je = j;
            while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
            while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
            // Compare numerically without overflow: strip leading zeros, then by length.
            size_t is = i, js = j;
            while (is + 1 < ie && a[is] == '0') ++is;
            while (js + 1 < je && b[js] == '0') ++js;
            const std::string na = a.substr(is, ie - is), nb = b.substr(js, je - js);
            if (na.size() != nb.size()) return na.size() < nb.size();
            if (na != nb) return na < nb;
            i = ie;
            j = je;
        } else {
            if (a[i] != b[j]) return a[i] < b[j];
            ++i;
            ++j;
        }
    }
    return a.size() - i < b.size() - j;
}

namespace {

bool isImageExtension(std::string ext) {
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    return ext == ".bmp" || ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".pgm" ||
           ext == ".jpg" || ext == ".jpeg";
}

bool isFrameFile(const fs::path& p) {
    const std::string stem = p.stem().string();
    return isImageExtension(p.extension().string()) &&
           (stem.rfind("frameSeq_", 0) == 0 || stem.rfind("patternFrames_", 0) == 0);
}

std::string sizeText(const cv::Mat& m) {
    return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

}  // namespace

std::vector<std::string> listFrameFiles(const std::string& dir) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        throw FrameError("frame folder '" + dir + "' does not exist or is not a folder");
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.is_regular_file() && isFrameFile(e.path())) files.push_back(e.path().string());
    if (files.empty())
        throw FrameError("frame folder '" + dir +
                         "' holds no frames (expected frameSeq_XX.bmp/png or patternFrames_XX.png)");
    std::sort(files.begin(), files.end(), [](const std::string& a, const std::string& b) {
        return naturalLess(fs::path(a).filename().string(), fs::path(b).filename().string());
    });
    return files;
}

FrameSequence readFrameSequence(const std::string& dir) {
    const std::vector<std::string> files = listFrameFiles(dir);
    FrameSequence frames;
    frames.reserve(files.size());
    for (const auto& f : files) {
        cv::Mat img;
        try {
            img = cv::imread(f, cv::IMREAD_UNCHANGED);
        } catch (const cv::Exception&) {
            img.release();
        }
        if (img.empty()) throw FrameError("frame '" + f + "' cannot be read (not a valid image)");
        if (img.depth() != CV_8U)
            throw FrameError("frame '" + f + "' is not an 8-bit image (" +
                             std::to_string(img.elemSize1() * 8) + "-bit samples)");
        if (img.channels() == 3 || img.channels() == 4) {
            std::vector<cv::Mat> ch;
            cv::split(img, ch);
            if (cv::countNonZero(ch[0] != ch[1]) || cv::countNonZero(ch[0] != ch[2]))
                throw FrameError("frame '" + f + "' is a colour image; frames must be grey");
            img = ch[0];
        } else if (img.channels() != 1) {
            throw FrameError("frame '" + f + "' has " + std::to_string(img.channels()) +
                             " channels; frames must be grey");
        }
        if (!frames.empty() && img.size() != frames.front().size())
            throw FrameError("frame '" + f + "' is " + sizeText(img) + " but '" + files.front() +
                             "' is " + sizeText(frames.front()) + " (mixed frame sizes)");
        frames.push_back(img);
    }
    return frames;
}

std::vector<std::string> listSequenceFolders(const std::string& dir) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        throw FrameError("sequence folder '" + dir + "' does not exist or is not a folder");
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.is_regular_file() && isFrameFile(e.path())) return {dir};
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        if (!e.is_directory()) continue;
        bool hasFrames = false;
        for (const auto& f : fs::directory_iterator(e.path(), ec))
            hasFrames = hasFrames || (f.is_regular_file() && isFrameFile(f.path()));
        if (hasFrames) out.push_back(e.path().string());
    }
    if (out.empty()) throw FrameError("folder '" + dir + "' holds no frame sequences");
    std::sort(out.begin(), out.end(), [](const std::string& a, const std::string& b) {
        return naturalLess(fs::path(a).filename().string(), fs::path(b).filename().string());
    });
    return out;
}

void writeFrameSequence(const std::string& dir, const FrameSequence& frames,
                        const std::string& prefix, const std::string& ext) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (!fs::is_directory(dir, ec)) throw FrameError("cannot create frame folder '" + dir + "'");
    for (size_t i = 0; i < frames.size(); ++i) {
        char num[32];
        std::snprintf(num, sizeof num, "%02zu", i);
        const fs::path target = fs::path(dir) / (prefix + num + ext);
        const fs::path tmp = fs::path(dir) / ("." + prefix + num + ".tmp" + ext);
        bool ok = false;
        try {
            ok = cv::imwrite(tmp.string(), frames[i]);
        } catch (const cv::Exception&) {
            ok = false;
        }
        if (!ok) {
            fs::remove(tmp, ec);
            throw FrameError("cannot write frame '" + target.string() + "'");
        }
        fs::rename(tmp, target, ec);
        if (ec) throw FrameError("cannot write frame '" + target.string() + "': " + ec.message());
    }
}

void checkFrameSequence(const FrameSequence& frames, int expectedCount, cv::Size expectedSize,
                        const std::string& source) {
    if (static_cast<int>(frames.size()) != expectedCount)
        throw FrameError("'" + source + "' holds " + std::to_string(frames.size()) +
                         " frames, but " + std::to_string(expectedCount) + " are needed");
    if (!frames.empty() && expectedSize.area() > 0 && frames[0].size() != expectedSize)
        throw FrameError("'" + source + "' has " + sizeText(frames[0]) +
                         " frames, but the calibration is for " +
                         std::to_string(expectedSize.width) + "x" +
                         std::to_string(expectedSize.height));
}

}  // namespace sl
