#include "core/calibration/calibrator.h"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <iomanip>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/io/frame_sequence_io.h"
#include "core/util/log.h"

namespace sl {

// ---------------------------------------------------------------------------------------------
// Flags

namespace {
struct FlagName {
    const char* name;
    int value;
};
const FlagName kFlagNames[] = {
    {"use_intrinsic_guess", cv::CALIB_USE_INTRINSIC_GUESS},
    {"fix_aspect_ratio", cv::CALIB_FIX_ASPECT_RATIO},
    {"fix_principal_point", cv::CALIB_FIX_PRINCIPAL_POINT},
    {"zero_tangent_dist", cv::CALIB_ZERO_TANGENT_DIST},
    {"fix_focal_length", cv::CALIB_FIX_FOCAL_LENGTH},
    {"fix_k1", cv::CALIB_FIX_K1},
    {"fix_k2", cv::CALIB_FIX_K2},
    {"fix_k3", cv::CALIB_FIX_K3},
    {"fix_k4", cv::CALIB_FIX_K4},
    {"fix_k5", cv::CALIB_FIX_K5},
    {"fix_k6", cv::CALIB_FIX_K6},
    {"rational_model", cv::CALIB_RATIONAL_MODEL},
    {"fix_intrinsic", cv::CALIB_FIX_INTRINSIC},
    {"same_focal_length", cv::CALIB_SAME_FOCAL_LENGTH},
};
}  // namespace

CalibrationFlags::CalibrationFlags()
    : camera(cv::CALIB_FIX_ASPECT_RATIO | cv::CALIB_FIX_PRINCIPAL_POINT | cv::CALIB_FIX_K2 |
             cv::CALIB_FIX_K3 | cv::CALIB_ZERO_TANGENT_DIST),
      projector(cv::CALIB_FIX_ASPECT_RATIO | cv::CALIB_FIX_K3),
      stereo(cv::CALIB_FIX_INTRINSIC) {}

int parseCalibrationFlags(const std::string& text) {
    std::string t = text;
    std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
    int flags = 0;
    std::stringstream ss(t);
    std::string item;
    while (std::getline(ss, item, ',')) {
        item.erase(0, item.find_first_not_of(" \t|"));
        item.erase(item.find_last_not_of(" \t|") + 1);
        if (item.rfind("calib_", 0) == 0) item = item.substr(6);
        if (item.empty() || item == "none") continue;
        bool ok = false;
        for (const auto& f : kFlagNames)
            if (item == f.name) {
                flags |= f.value;
                ok = true;
            }
        if (!ok) throw CalibrationError("unknown calibration flag '" + item + "'");
    }
    return flags;
}

std::string calibrationFlagsToString(int flags) {
    std::string s;
    for (const auto& f : kFlagNames)
        if ((flags & f.value) == f.value && f.value != 0)
            s += (s.empty() ? "" : ",") + std::string(f.name);
    return s.empty() ? "none" : s;
}

std::string toString(ViewStatus s) {
    switch (s) {
        case ViewStatus::Pending: return "pending";
        case ViewStatus::Unreadable: return "unreadable";
        case ViewStatus::TargetNotFound: return "target not found";
        case ViewStatus::TooFewPoints: return "too few points";
        case ViewStatus::Detected: return "detected";
        case ViewStatus::Used: return "used";
        case ViewStatus::Rejected: return "rejected (outlier)";
        case ViewStatus::Disabled: return "disabled";
    }
    return "?";
}

// ---------------------------------------------------------------------------------------------
// Calibrator

struct Calibrator::Pending {
    FrameSequence frames;
    DecodedMaps maps;
    bool decoded = false;
};

Calibrator::Calibrator(CalibratorOptions options) : options_(std::move(options)) {
    options_.target.validate();
    if (options_.screenSize.width <= 0 || options_.screenSize.height <= 0)
        throw CalibrationError("calibration: the projector screen size (W x H) must be set");
    if (options_.minViews < 1) options_.minViews = 1;
}

Calibrator::~Calibrator() = default;

size_t Calibrator::addSequence(FrameSequence frames, const std::string& name) {
    CalibrationView v;
    v.name = name;
    auto p = std::make_unique<Pending>();
    p->frames = std::move(frames);
    views_.push_back(std::move(v));
    pending_.push_back(std::move(p));
    return views_.size() - 1;
}

size_t Calibrator::addSequenceFolder(const std::string& dir) {
    std::string name = dir;
    while (name.size() > 1 && name.back() == '/') name.pop_back();
    const auto slash = name.find_last_of('/');
    if (slash != std::string::npos) name = name.substr(slash + 1);
    try {
        return addSequence(readFrameSequence(dir), name);
    } catch (const std::exception& e) {
        CalibrationView v;
        v.name = name;
        v.status = ViewStatus::Unreadable;
        v.message = e.what();
        views_.push_back(std::move(v));
        pending_.push_back(nullptr);
        return views_.size() - 1;
    }
}

size_t Calibrator::addDecoded(const DecodedMaps& maps, const std::string& name) {
    CalibrationView v;
    v.name = name;
    auto p = std::make_unique<Pending>();
    p->maps = maps;
    p->decoded = true;
    views_.push_back(std::move(v));
    pending_.push_back(std::move(p));
    return views_.size() - 1;
}

void Calibrator::setEnabled(size_t i, bool enabled) {
    if (i >= views_.size()) throw CalibrationError("calibration: no view " + std::to_string(i));
    views_[i].enabled = enabled;
}

void Calibrator::processView(size_t i) {
    CalibrationView& v = views_[i];
    Pending* p = pending_[i].get();
    if (v.status != ViewStatus::Pending || !p) return;
    auto fail = [&](ViewStatus s, const std::string& m) {
        v.status = s;
        v.message = m;
        pending_[i].reset();
        logWarning("calibration view '" + v.name + "': " + m);
    };
    try {
        if (!p->decoded) {
            auto decoder = CodecRegistry::instance().createDecoder(
                "Calibration", CodecParams{options_.screenSize.width, options_.screenSize.height,
                                           CodecDir::Both});
            const int n = decoder->numPatterns();
            if (int(p->frames.size()) != n)
                return fail(ViewStatus::Unreadable,
                            std::to_string(p->frames.size()) + " frames, the Calibration codec needs " +
                                std::to_string(n) + " (H fine x3, H cue x3, V fine x3, V cue x3)");
            for (size_t k = 0; k < p->frames.size(); ++k) {
                const cv::Mat& f = p->frames[k];
                if (f.empty() || f.type() != CV_8UC1)
                    return fail(ViewStatus::Unreadable,
                                "frame " + std::to_string(k) + " is empty or not 8-bit grey");
                if (f.size() != p->frames[0].size())
                    return fail(ViewStatus::Unreadable,
                                "frame " + std::to_string(k) + " has a different size");
            }
            p->maps = decoder->decode(p->frames);
            p->frames.clear();
            p->decoded = true;
        }
        const DecodedMaps& m = p->maps;
        if (m.up.empty() || m.vp.empty() || m.mask.empty() || m.shading.empty())
            return fail(ViewStatus::Unreadable, "decoding gave no up/vp/mask/shading");
        if (frameSize_.area() == 0) frameSize_ = m.size();
        if (m.size() != frameSize_) {
            std::ostringstream o;
            o << "frame size " << m.size().width << "x" << m.size().height << " differs from "
              << frameSize_.width << "x" << frameSize_.height << " of the first view";
            return fail(ViewStatus::Unreadable, o.str());
        }
        v.shading = m.shading.clone();
        v.detection = detectTarget(m.shading, options_.target);
        if (!v.detection.found) return fail(ViewStatus::TargetNotFound, v.detection.message);
        const auto proj = mapToProjector(m, v.detection.imagePoints, options_.mapping);
        v.objectPoints.clear();
        v.cameraPoints.clear();
        v.projectorPoints.clear();
        for (size_t k = 0; k < proj.size(); ++k) {
            if (!proj[k]) continue;
            v.objectPoints.push_back(v.detection.objectPoints[k]);
            v.cameraPoints.push_back(v.detection.imagePoints[k]);
            v.projectorPoints.push_back(*proj[k]);
        }
        v.mappedPoints = int(v.cameraPoints.size());
        std::ostringstream note;
        if (!v.detection.message.empty()) note << v.detection.message;
        const int skipped = int(proj.size()) - v.mappedPoints;
        if (skipped > 0)
            note << (note.tellp() > 0 ? "; " : "") << skipped
                 << " point(s) skipped (unusable projector neighbourhood)";
        v.message = note.str();
        if (v.mappedPoints < options_.minPointsPerView)
            return fail(ViewStatus::TooFewPoints,
                        "only " + std::to_string(v.mappedPoints) +
                            " points map into the projector (need " +
                            std::to_string(options_.minPointsPerView) + ")");
        v.status = ViewStatus::Detected;
        pending_[i].reset();
    } catch (const std::exception& e) {
        fail(ViewStatus::Unreadable, e.what());
    }
}

void Calibrator::processViews(const CalibrationProgress& progress) {
    for (size_t i = 0; i < views_.size(); ++i) {
        if (progress)
            progress(0.8 * double(i) / double(views_.size()), "processing " + views_[i].name);
        processView(i);
    }
}

namespace {

double rms(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b) {
    if (a.empty()) return 0;
    double s = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        const cv::Point2f d = a[i] - b[i];
        s += double(d.x) * d.x + double(d.y) * d.y;
    }
    return std::sqrt(s / double(a.size()));
}

cv::Matx33d toMatx(const cv::Mat& m) {
    cv::Matx33d r;
    cv::Mat(m).convertTo(cv::Mat(3, 3, CV_64F, r.val), CV_64F);
    return r;
}

cv::Vec<double, 5> toVec5(const cv::Mat& m) {
    cv::Vec<double, 5> r(0, 0, 0, 0, 0);
    cv::Mat d;
    m.convertTo(d, CV_64F);
    for (int i = 0; i < std::min(5, int(d.total())); ++i) r[i] = d.ptr<double>()[i];
    return r;
}

struct MonoSolve {
    cv::Mat K, dist;
    std::vector<cv::Mat> rvecs, tvecs;
    std::vector<double> std;
    std::vector<double> perView;
    double rms = 0;
};

MonoSolve solveMono(const std::vector<std::vector<cv::Point3f>>& obj,
                    const std::vector<std::vector<cv::Point2f>>& img, cv::Size size, int flags,
                    int iterations) {
    MonoSolve s;
    s.K = cv::Mat::eye(3, 3, CV_64F);
    s.dist = cv::Mat::zeros(5, 1, CV_64F);
    cv::Mat stdIntr, stdExtr, perView;
    s.rms = cv::calibrateCamera(
        obj, img, size, s.K, s.dist, s.rvecs, s.tvecs, stdIntr, stdExtr, perView, flags,
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, iterations, DBL_EPSILON));
    for (int i = 0; i < std::min(9, int(stdIntr.total())); ++i) s.std.push_back(stdIntr.at<double>(i));
    // With a fixed aspect ratio OpenCV estimates fy only; fx = ratio * fy has the scaled std.
    if ((flags & cv::CALIB_FIX_ASPECT_RATIO) && s.std.size() > 1 && s.std[0] == 0)
        s.std[0] = s.std[1] * s.K.at<double>(0, 0) / s.K.at<double>(1, 1);
    for (int i = 0; i < int(perView.total()); ++i) s.perView.push_back(perView.at<double>(i));
    return s;
}

// Standard deviations of the stereo rotation vector and translation: Gauss-Newton covariance
// sigma² (J^T J)^-1 over (rvec, T, board pose per view), with J by central differences.
void stereoStdDev(const std::vector<const CalibrationView*>& used, const CalibrationData& d,
                  const std::vector<cv::Mat>& camR, const std::vector<cv::Mat>& camT,
                  double stereoRms, cv::Vec3d& rStd, cv::Vec3d& tStd) {
    const int nv = int(used.size());
    const int np = 6 + 6 * nv;
    cv::Mat Kc(d.Kc), kc(d.kc), Kp(d.Kp), kp(d.kp);
    cv::Mat x(np, 1, CV_64F);
    cv::Mat rp;
    cv::Rodrigues(cv::Mat(d.Rp), rp);
    for (int k = 0; k < 3; ++k) {
        x.at<double>(k) = rp.at<double>(k);
        x.at<double>(3 + k) = d.Tp[k];
    }
    for (int v = 0; v < nv; ++v)
        for (int k = 0; k < 3; ++k) {
            x.at<double>(6 + 6 * v + k) = camR[size_t(v)].at<double>(k);
            x.at<double>(9 + 6 * v + k) = camT[size_t(v)].at<double>(k);
        }
    int m = 0;
    for (auto* v : used) m += 4 * int(v->objectPoints.size());
    auto residual = [&](const cv::Mat& p) {
        cv::Mat r(m, 1, CV_64F);
        int o = 0;
        cv::Mat R;
        cv::Rodrigues(p.rowRange(0, 3), R);
        const cv::Mat T = p.rowRange(3, 6);
        for (int v = 0; v < nv; ++v) {
            const cv::Mat rv = p.rowRange(6 + 6 * v, 9 + 6 * v), tv = p.rowRange(9 + 6 * v, 12 + 6 * v);
            std::vector<cv::Point2f> pc, pp;
            cv::projectPoints(used[size_t(v)]->objectPoints, rv, tv, Kc, kc, pc);
            cv::Mat Rv;
            cv::Rodrigues(rv, Rv);
            cv::Mat rpv;
            cv::Rodrigues(R * Rv, rpv);
            const cv::Mat tpv = R * tv + T;
            cv::projectPoints(used[size_t(v)]->objectPoints, rpv, tpv, Kp, kp, pp);
            const auto& qc = used[size_t(v)]->cameraPoints;
            const auto& qp = used[size_t(v)]->projectorPoints;
            for (size_t i = 0; i < pc.size(); ++i) {
                r.at<double>(o++) = pc[i].x - qc[i].x;
                r.at<double>(o++) = pc[i].y - qc[i].y;
                r.at<double>(o++) = pp[i].x - qp[i].x;
                r.at<double>(o++) = pp[i].y - qp[i].y;
            }
        }
        return r;
    };
    cv::Mat J(m, np, CV_64F);
    for (int j = 0; j < np; ++j) {
        const double h = j % 6 < 3 ? 1e-6 : 1e-4;
        cv::Mat a = x.clone(), b = x.clone();
        a.at<double>(j) += h;
        b.at<double>(j) -= h;
        cv::Mat col = (residual(a) - residual(b)) / (2 * h);
        col.copyTo(J.col(j));
    }
    cv::Mat JtJ = J.t() * J, cov;
    if (cv::invert(JtJ, cov, cv::DECOMP_SVD) == 0) return;
    // stereoRms is the RMS per point (2-D distance); per residual coordinate divide by 2.
    const double sigma2 = stereoRms * stereoRms / 2.0 * double(m) / std::max(1, m - np);
    for (int k = 0; k < 3; ++k) {
        rStd[k] = std::sqrt(std::max(0.0, sigma2 * cov.at<double>(k, k)));
        tStd[k] = std::sqrt(std::max(0.0, sigma2 * cov.at<double>(3 + k, 3 + k)));
    }
}

std::string nowString() {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    localtime_r(&t, &tm);
    char buf[64];
    std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &tm);
    return buf;
}

}  // namespace

CalibrationResult Calibrator::calibrate(const CalibrationProgress& progress) {
    processViews(progress);
    CalibrationResult res;
    res.options = options_;

    std::vector<size_t> active;
    std::ostringstream failures;
    for (size_t i = 0; i < views_.size(); ++i) {
        CalibrationView& v = views_[i];
        if (v.status == ViewStatus::Used || v.status == ViewStatus::Rejected ||
            v.status == ViewStatus::Disabled)
            v.status = ViewStatus::Detected;
        if (v.status == ViewStatus::Detected && !v.enabled) v.status = ViewStatus::Disabled;
        if (v.status == ViewStatus::Detected)
            active.push_back(i);
        else if (v.status != ViewStatus::Disabled)
            failures << "\n  " << v.name << ": " << toString(v.status) << " - " << v.message;
    }
    if (int(active.size()) < options_.minViews)
        throw CalibrationError("calibration needs at least " + std::to_string(options_.minViews) +
                               " usable views, got " + std::to_string(active.size()) +
                               failures.str());

    const auto& F = options_.flags;
    MonoSolve cam, proj;
    std::vector<std::vector<cv::Point3f>> Q;
    std::vector<std::vector<cv::Point2f>> qc, qp;
    for (;;) {
        if (progress) progress(0.85, "camera and projector intrinsics");
        Q.clear();
        qc.clear();
        qp.clear();
        for (size_t i : active) {
            Q.push_back(views_[i].objectPoints);
            qc.push_back(views_[i].cameraPoints);
            qp.push_back(views_[i].projectorPoints);
        }
        cam = solveMono(Q, qc, frameSize_, F.camera, F.cameraIterations);
        proj = solveMono(Q, qp, options_.screenSize, F.projector, F.projectorIterations);
        if (!options_.rejectOutliers || int(active.size()) <= options_.minViews) break;
        // The worst view by either error, relative to that error's median.
        auto median = [](std::vector<double> e) {
            std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
            return e[e.size() / 2];
        };
        const double mc = median(cam.perView), mp = median(proj.perView);
        int worst = -1;
        double worstRatio = 0;
        for (size_t k = 0; k < active.size(); ++k) {
            const double rc = cam.perView[k] > options_.outlierMinError ? cam.perView[k] / mc : 0;
            const double rp = proj.perView[k] > options_.outlierMinError ? proj.perView[k] / mp : 0;
            const double r = std::max(rc, rp);
            if (r > options_.outlierFactor && r > worstRatio) {
                worstRatio = r;
                worst = int(k);
            }
        }
        if (worst < 0) break;
        CalibrationView& v = views_[active[size_t(worst)]];
        v.status = ViewStatus::Rejected;
        std::ostringstream o;
        o << "view '" << v.name << "' rejected as an outlier: camera RMS " << std::fixed
          << std::setprecision(3) << cam.perView[size_t(worst)] << " px, projector RMS "
          << proj.perView[size_t(worst)] << " px (medians " << mc << " / " << mp << " px)";
        res.notes.push_back(o.str());
        logWarning("calibration: " + o.str());
        active.erase(active.begin() + worst);
    }

    if (progress) progress(0.92, "stereo extrinsics");
    cv::Mat Kc = cam.K.clone(), kc = cam.dist.clone(), Kp = proj.K.clone(), kp = proj.dist.clone();
    cv::Mat R, T, E, Fm, perViewStereo;
    const double stereoRms = cv::stereoCalibrate(
        Q, qc, qp, Kc, kc, Kp, kp, frameSize_, R, T, E, Fm, perViewStereo, F.stereo,
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, F.stereoIterations,
                         DBL_EPSILON));

    CalibrationData& d = res.data;
    d.Kc = toMatx(Kc);
    d.kc = toVec5(kc);
    d.Kp = toMatx(Kp);
    d.kp = toVec5(kp);
    d.Rp = toMatx(R);
    d.Tp = cv::Vec3d(T.at<double>(0), T.at<double>(1), T.at<double>(2));
    d.cam_error = cam.rms;
    d.proj_error = proj.rms;
    d.stereo_error = stereoRms;
    d.frameWidth = frameSize_.width;
    d.frameHeight = frameSize_.height;
    d.screenResX = options_.screenSize.width;
    d.screenResY = options_.screenSize.height;
    d.calibrationDate = nowString();
    res.cameraStdDev = cam.std;
    res.projectorStdDev = proj.std;

    // Per-view residuals: used views from the solves; others (rejected) by a pose fit with the
    // final intrinsics so that the report shows how far off they are.
    std::vector<const CalibrationView*> used;
    for (size_t k = 0; k < active.size(); ++k) {
        CalibrationView& v = views_[active[k]];
        v.status = ViewStatus::Used;
        cv::projectPoints(v.objectPoints, cam.rvecs[k], cam.tvecs[k], Kc, kc, v.cameraReprojected);
        cv::projectPoints(v.objectPoints, proj.rvecs[k], proj.tvecs[k], Kp, kp,
                          v.projectorReprojected);
        v.cameraError = rms(v.cameraPoints, v.cameraReprojected);
        v.projectorError = rms(v.projectorPoints, v.projectorReprojected);
        if (perViewStereo.rows > int(k)) {
            const double a = perViewStereo.at<double>(int(k), 0), b = perViewStereo.at<double>(int(k), 1);
            v.stereoError = std::sqrt(0.5 * (a * a + b * b));
        }
        used.push_back(&v);
    }
    for (auto& v : views_) {
        if (v.status != ViewStatus::Rejected) continue;
        cv::Mat rv, tv;
        if (cv::solvePnP(v.objectPoints, v.cameraPoints, Kc, kc, rv, tv)) {
            cv::projectPoints(v.objectPoints, rv, tv, Kc, kc, v.cameraReprojected);
            v.cameraError = rms(v.cameraPoints, v.cameraReprojected);
        }
        if (cv::solvePnP(v.objectPoints, v.projectorPoints, Kp, kp, rv, tv)) {
            cv::projectPoints(v.objectPoints, rv, tv, Kp, kp, v.projectorReprojected);
            v.projectorError = rms(v.projectorPoints, v.projectorReprojected);
        }
    }
    if (progress) progress(0.97, "standard deviations");
    stereoStdDev(used, d, cam.rvecs, cam.tvecs, stereoRms, res.rotationStdDev, res.translationStdDev);

    auto column = [](const std::vector<double>& x) { return cv::Mat(x, true); };
    d.extraKeys = {{"cam_std", column(cam.std)},
                   {"proj_std", column(proj.std)},
                   {"Rp_rvec_std", cv::Mat(res.rotationStdDev, true)},
                   {"Tp_std", cv::Mat(res.translationStdDev, true)}};
    for (const auto& v : views_)
        if (v.detection.swapped) res.notes.push_back("view '" + v.name + "': " + v.detection.message);
    res.views = views_;
    if (progress) progress(1.0, "done");
    logInfo("calibration done: camera " + std::to_string(d.cam_error) + " px, projector " +
            std::to_string(d.proj_error) + " px, stereo " + std::to_string(d.stereo_error) + " px");
    return res;
}

// ---------------------------------------------------------------------------------------------
// Results

int CalibrationResult::usedViews() const {
    int n = 0;
    for (const auto& v : views)
        if (v.status == ViewStatus::Used) ++n;
    return n;
}

namespace {
std::string fmtStd(const std::vector<double>& s, int i) {
    std::ostringstream o;
    o << std::fixed << std::setprecision(4) << (i < int(s.size()) ? s[size_t(i)] : 0.0);
    return o.str();
}
}  // namespace

std::string CalibrationResult::report() const {
    const CalibrationData& d = data;
    std::ostringstream o;
    o << std::fixed;
    o << "SLStudio calibration report\n";
    o << "Date: " << d.calibrationDate << "\n";
    o << "Target: " << options.target.describe() << "\n";
    o << "Projector mapping: " << toString(options.mapping.method);
    if (options.mapping.method == ProjectorMappingMethod::LocalHomography)
        o << " (" << toString(options.mapping.robust) << ")";
    o << ", window radius " << std::setprecision(1) << options.mapping.windowRadius << " px\n";
    o << "Views: " << views.size() << " given, " << usedViews() << " used\n\n";

    auto intrinsics = [&](const char* title, const cv::Matx33d& K, const cv::Vec<double, 5>& k,
                          const std::vector<double>& s, int w, int h, int flags, double err) {
        o << title << " (" << w << "x" << h << ", flags " << calibrationFlagsToString(flags) << ")\n";
        o << std::setprecision(3);
        o << "  focal length      [" << K(0, 0) << " " << K(1, 1) << "] +- [" << fmtStd(s, 0) << " "
          << fmtStd(s, 1) << "]\n";
        o << std::setprecision(3);
        o << "  principal point   [" << K(0, 2) << " " << K(1, 2) << "] +- [" << fmtStd(s, 2) << " "
          << fmtStd(s, 3) << "]\n";
        o << std::setprecision(5);
        o << "  distortion        [" << k[0] << " " << k[1] << " " << k[2] << " " << k[3] << " " << k[4]
          << "] +- [" << fmtStd(s, 4) << " " << fmtStd(s, 5) << " " << fmtStd(s, 6) << " "
          << fmtStd(s, 7) << " " << fmtStd(s, 8) << "]\n";
        o << std::setprecision(4) << "  RMS reprojection  " << err << " px\n\n";
    };
    intrinsics("Camera", d.Kc, d.kc, cameraStdDev, d.frameWidth, d.frameHeight, options.flags.camera,
               d.cam_error);
    intrinsics("Projector", d.Kp, d.kp, projectorStdDev, d.screenResX, d.screenResY,
               options.flags.projector, d.proj_error);

    cv::Vec3d rvec;
    cv::Rodrigues(cv::Mat(d.Rp), rvec);
    const double deg = 180.0 / CV_PI;
    o << "Stereo (camera -> projector, flags " << calibrationFlagsToString(options.flags.stereo) << ")\n";
    o << std::setprecision(6);
    for (int r = 0; r < 3; ++r)
        o << (r == 0 ? "  Rp                " : "                    ") << "[" << d.Rp(r, 0) << " "
          << d.Rp(r, 1) << " " << d.Rp(r, 2) << "]\n";
    o << std::setprecision(4) << "  rotation vector   [" << rvec[0] * deg << " " << rvec[1] * deg
      << " " << rvec[2] * deg << "] deg +- [" << rotationStdDev[0] * deg << " "
      << rotationStdDev[1] * deg << " " << rotationStdDev[2] * deg << "], angle "
      << cv::norm(rvec) * deg << " deg\n";
    o << std::setprecision(3) << "  Tp                [" << d.Tp[0] << " " << d.Tp[1] << " " << d.Tp[2]
      << "] mm +- [" << translationStdDev[0] << " " << translationStdDev[1] << " "
      << translationStdDev[2] << "], |Tp| " << cv::norm(d.Tp) << " mm\n";
    o << std::setprecision(4) << "  RMS reprojection  " << d.stereo_error << " px\n\n";

    o << "Per view (RMS px)          status                points   camera  projector  stereo\n";
    for (const auto& v : views) {
        std::string name = v.name.substr(0, 26);
        o << "  " << name << std::string(26 - name.size(), ' ');
        std::string st = toString(v.status);
        o << st << std::string(st.size() < 20 ? 20 - st.size() : 1, ' ');
        auto num = [&](double x) {
            std::ostringstream t;
            if (x < 0)
                t << "    -";
            else
                t << std::fixed << std::setprecision(3) << x;
            return t.str();
        };
        o << std::setw(8) << v.mappedPoints << "   " << std::setw(6) << num(v.cameraError) << "  "
          << std::setw(9) << num(v.projectorError) << "  " << std::setw(6) << num(v.stereoError) << "\n";
        if (!v.message.empty()) o << "      " << v.message << "\n";
    }
    if (!notes.empty()) {
        o << "\nNotes\n";
        for (const auto& n : notes) o << "  " << n << "\n";
    }
    return o.str();
}

cv::Mat CalibrationResult::residualImage(size_t i, double mag) const {
    if (i >= views.size() || views[i].shading.empty()) return {};
    const CalibrationView& v = views[i];
    cv::Mat img;
    cv::cvtColor(v.shading, img, cv::COLOR_GRAY2BGR);
    const int thick = std::max(1, img.cols / 800);
    for (const auto& p : v.detection.imagePoints)
        cv::circle(img, p, 2 * thick, cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
    // The board origin (first point) and its column direction show the ordering rule.
    if (v.detection.imagePoints.size() > 1) {
        const auto& ip = v.detection.imagePoints;
        cv::circle(img, ip[0], 6 * thick, cv::Scalar(0, 0, 255), thick, cv::LINE_AA);
        cv::line(img, ip[0], ip[1], cv::Scalar(0, 0, 255), thick, cv::LINE_AA);
    }
    const bool haveC = v.cameraReprojected.size() == v.cameraPoints.size();
    const bool haveP = v.projectorReprojected.size() == v.projectorPoints.size();
    for (size_t k = 0; k < v.cameraPoints.size(); ++k) {
        const cv::Point2f p = v.cameraPoints[k];
        if (haveP) {
            const cv::Point2f e = v.projectorReprojected[k] - v.projectorPoints[k];
            cv::arrowedLine(img, p, p + float(mag) * e, cv::Scalar(0, 140, 255), thick, cv::LINE_AA, 0, 0.25);
        }
        if (haveC) {
            const cv::Point2f e = v.cameraReprojected[k] - p;
            cv::arrowedLine(img, p, p + float(mag) * e, cv::Scalar(0, 220, 0), thick, cv::LINE_AA, 0, 0.25);
        }
    }
    std::ostringstream t;
    t << v.name << ": " << toString(v.status) << std::fixed << std::setprecision(3);
    if (v.cameraError >= 0) t << "  camera " << v.cameraError << " px";
    if (v.projectorError >= 0) t << "  projector " << v.projectorError << " px";
    t << "  (arrows x" << std::setprecision(0) << mag << ")";
    const double fs = img.cols / 1400.0;
    cv::putText(img, t.str(), {20, int(40 * fs) + 10}, cv::FONT_HERSHEY_SIMPLEX, fs,
                cv::Scalar(255, 255, 255), std::max(1, int(2 * fs)), cv::LINE_AA);
    return img;
}

}  // namespace sl
