#include "core/calibration/calibration_data.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <opencv2/core/persistence.hpp>

#include "core/error.h"
#include "core/io/point_cloud_io.h"

namespace sl {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) {
    throw CalibrationError("calibration file '" + path + "': " + what);
}

cv::Mat readMatrix(const cv::FileStorage& fs, const std::string& path, const std::string& key) {
    const cv::FileNode node = fs[key];
    if (node.empty() || node.isNone()) fail(path, "missing key '" + key + "'");
    cv::Mat m;
    try {
        node >> m;
    } catch (const cv::Exception&) {
        fail(path, "key '" + key + "' is not a matrix");
    }
    if (m.empty()) fail(path, "key '" + key + "' is not a matrix");
    if (m.channels() != 1) fail(path, "key '" + key + "' must have one channel");
    m.convertTo(m, CV_64F);
    for (int r = 0; r < m.rows; ++r)
        for (int c = 0; c < m.cols; ++c)
            if (!std::isfinite(m.at<double>(r, c)))
                fail(path, "key '" + key + "' holds a non-finite value");
    return m;
}

template <int R, int C>
cv::Matx<double, R, C> readMatx(const cv::FileStorage& fs, const std::string& path,
                                const std::string& key) {
    cv::Mat m = readMatrix(fs, path, key);
    if (m.rows != R || m.cols != C)
        fail(path, "key '" + key + "' must be " + std::to_string(R) + "x" + std::to_string(C) +
                       ", found " + std::to_string(m.rows) + "x" + std::to_string(m.cols));
    return cv::Matx<double, R, C>(m);
}

template <int N>
cv::Vec<double, N> readVector(const cv::FileStorage& fs, const std::string& path,
                              const std::string& key) {
    cv::Mat m = readMatrix(fs, path, key);
    if (!((m.rows == N && m.cols == 1) || (m.rows == 1 && m.cols == N)))
        fail(path, "key '" + key + "' must be a " + std::to_string(N) + "-vector, found " +
                       std::to_string(m.rows) + "x" + std::to_string(m.cols));
    cv::Vec<double, N> v;
    for (int i = 0; i < N; ++i) v[i] = m.at<double>(i);
    return v;
}

double readReal(const cv::FileStorage& fs, const std::string& path, const std::string& key) {
    const cv::FileNode node = fs[key];
    if (node.empty() || node.isNone()) fail(path, "missing key '" + key + "'");
    if (!node.isReal() && !node.isInt()) fail(path, "key '" + key + "' is not a number");
    const double v = node.real();
    if (!std::isfinite(v)) fail(path, "key '" + key + "' holds a non-finite value");
    return v;
}

int readPositiveInt(const cv::FileStorage& fs, const std::string& path, const std::string& key) {
    const cv::FileNode node = fs[key];
    if (node.empty() || node.isNone()) fail(path, "missing key '" + key + "'");
    if (!node.isInt()) fail(path, "key '" + key + "' is not an integer");
    const int v = static_cast<int>(node);
    if (v <= 0) fail(path, "key '" + key + "' must be positive, found " + std::to_string(v));
    return v;
}

template <int R, int C>
cv::Mat asFloat(const cv::Matx<double, R, C>& m) {
    cv::Mat f;
    cv::Mat(m).convertTo(f, CV_32F);
    return f;
}

std::string formatRows(const cv::Mat& m, const char* rowSep, const char* colSep) {
    std::ostringstream os;
    for (int r = 0; r < m.rows; ++r) {
        for (int c = 0; c < m.cols; ++c) {
            char buf[64];
            std::snprintf(buf, sizeof buf, "%f", m.at<double>(r, c));
            os << buf << (c + 1 < m.cols ? colSep : "");
        }
        os << (r + 1 < m.rows ? rowSep : "");
    }
    return os.str();
}

std::string extensionOf(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    for (auto& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    return ext;
}

void writeText(const std::string& path, const std::string& text) {
    writeFileAtomically(path, [&](const std::string& tmp) {
        std::ofstream f(tmp, std::ios::binary);
        f << text;
        f.close();
        if (!f) throw CalibrationError("cannot write calibration export '" + path + "'");
    });
}

}  // namespace

void CalibrationData::validate(const std::string& what) const {
    auto bad = [&](const std::string& m) { throw CalibrationError(what + ": " + m); };
    if (frameWidth <= 0 || frameHeight <= 0) bad("frame size must be positive");
    if (screenResX <= 0 || screenResY <= 0) bad("projector screen size must be positive");
    if (!(Kc(0, 0) > 0 && Kc(1, 1) > 0)) bad("camera focal length (Kc) must be positive");
    if (!(Kp(0, 0) > 0 && Kp(1, 1) > 0)) bad("projector focal length (Kp) must be positive");
    if (std::fabs(Kc(2, 2) - 1.0) > 1e-6 || std::fabs(Kp(2, 2) - 1.0) > 1e-6)
        bad("intrinsic matrices must have 1 in their last element");
    const double det = cv::determinant(Rp);
    if (std::fabs(det - 1.0) > 1e-3) bad("Rp is not a rotation (determinant " + std::to_string(det) + ")");
}

CalibrationData CalibrationData::load(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) fail(path, "file does not exist");
    cv::FileStorage fs;
    try {
        if (!fs.open(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_AUTO))
            fail(path, "cannot be opened");
    } catch (const cv::Exception& e) {
        fail(path, std::string("not a valid OpenCV XML/YAML file (") + e.err + ")");
    }
    CalibrationData c;
    c.Kc = readMatx<3, 3>(fs, path, "Kc");
    c.kc = readVector<5>(fs, path, "kc");
    c.Kp = readMatx<3, 3>(fs, path, "Kp");
    c.kp = readVector<5>(fs, path, "kp");
    c.Rp = readMatx<3, 3>(fs, path, "Rp");
    c.Tp = readVector<3>(fs, path, "Tp");
    c.cam_error = readReal(fs, path, "cam_error");
    c.proj_error = readReal(fs, path, "proj_error");
    c.stereo_error = readReal(fs, path, "stereo_error");
    c.frameWidth = readPositiveInt(fs, path, "frameWidth");
    c.frameHeight = readPositiveInt(fs, path, "frameHeight");
    c.screenResX = readPositiveInt(fs, path, "screenResX");
    c.screenResY = readPositiveInt(fs, path, "screenResY");
    const cv::FileNode date = fs["calibrationDate"];
    if (date.isString()) c.calibrationDate = static_cast<std::string>(date);
    c.validate("calibration file '" + path + "'");
    return c;
}

void CalibrationData::save(const std::string& path) const {
    validate("calibration to save as '" + path + "'");
    writeFileAtomically(path, [&](const std::string& tmp) {
        // FileStorage chooses the format by extension: the temporary name keeps ".xml".
        cv::FileStorage fs(tmp, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_XML);
        if (!fs.isOpened()) throw CalibrationError("cannot write calibration file '" + path + "'");
        fs << "Kc" << asFloat(Kc);
        fs << "kc" << asFloat(cv::Matx<double, 5, 1>(kc.val));
        fs << "Kp" << asFloat(Kp);
        fs << "kp" << asFloat(cv::Matx<double, 5, 1>(kp.val));
        fs << "Rp" << asFloat(Rp);
        fs << "Tp" << asFloat(cv::Matx<double, 3, 1>(Tp.val));
        fs << "cam_error" << cam_error;
        fs << "proj_error" << proj_error;
        fs << "stereo_error" << stereo_error;
        fs << "frameWidth" << frameWidth;
        fs << "frameHeight" << frameHeight;
        fs << "screenResX" << screenResX;
        fs << "screenResY" << screenResY;
        if (!calibrationDate.empty()) fs << "calibrationDate" << calibrationDate;
        for (const auto& [key, value] : extraKeys) fs << key << value;
        fs.release();
    });
}

void CalibrationData::exportSlcalib(const std::string& path) const {
    std::ostringstream os;
    os << "#V1.0 SLStudio calibration\n";
    os << "#Calibration time: " << calibrationDate << "\n";
    os << "Kc\n" << formatRows(cv::Mat(Kc), "\n", " ") << "\n\n";
    os << "kc\n" << formatRows(cv::Mat(cv::Matx<double, 1, 5>(kc.val)), "\n", " ") << "\n\n";
    os << "Kp\n" << formatRows(cv::Mat(Kp), "\n", " ") << "\n\n";
    os << "kp\n" << formatRows(cv::Mat(cv::Matx<double, 1, 5>(kp.val)), "\n", " ") << "\n\n";
    os << "Rp\n" << formatRows(cv::Mat(Rp), "\n", " ") << "\n\n";
    os << "Tp\n" << formatRows(cv::Mat(cv::Matx<double, 1, 3>(Tp.val)), "\n", " ") << "\n\n";
    char buf[128];
    std::snprintf(buf, sizeof buf, "cam_error: %f\nproj_error: %f\nstereo_error: %f\n", cam_error,
                  proj_error, stereo_error);
    os << buf;
    writeText(path, os.str());
}

void CalibrationData::exportMatlab(const std::string& path) const {
    std::ostringstream os;
    auto mat = [&](const char* name, const cv::Mat& m) {
        os << name << " = [" << formatRows(m, "; ", ", ") << "];\n";
    };
    os << "%%SLStudio calibration\n";
    mat("Kc", cv::Mat(Kc));
    mat("kc", cv::Mat(cv::Matx<double, 1, 5>(kc.val)));
    mat("Kp", cv::Mat(Kp));
    mat("kp", cv::Mat(cv::Matx<double, 1, 5>(kp.val)));
    mat("Rp", cv::Mat(Rp));
    mat("Tp", cv::Mat(cv::Matx<double, 3, 1>(Tp.val)));
    os << std::setprecision(10) << "cam_error = " << cam_error << ";\nproj_error = " << proj_error
       << ";\nstereo_error = " << stereo_error << ";\n";
    os << "frameWidth = " << frameWidth << ";\nframeHeight = " << frameHeight
       << ";\nscreenResX = " << screenResX << ";\nscreenResY = " << screenResY << ";\n";
    writeText(path, os.str());
}

void CalibrationData::exportAs(const std::string& path) const {
    const std::string ext = extensionOf(path);
    if (ext == ".xml")
        save(path);
    else if (ext == ".slcalib")
        exportSlcalib(path);
    else if (ext == ".m")
        exportMatlab(path);
    else
        throw CalibrationError("cannot export calibration to '" + path +
                               "': unknown extension (use .xml, .slcalib or .m)");
}

}  // namespace sl
