#include "app/app_settings.h"

#include <QDir>
#include <QFileInfo>
#include <QStandardPaths>
#include <algorithm>
#include <filesystem>

#include "core/sim/rig.h"
#include "core/util/log.h"

namespace sl::app {

namespace {

void rejected(const char* key, const QVariant& value, const std::string& why,
              const std::string& fallback) {
    logWarning(std::string("Settings: ") + key + " = '" + value.toString().toStdString() +
               "' is invalid (" + why + "); using the default '" + fallback + "'");
}

QString readString(QSettings& s, const char* key, const QString& def) {
    const QVariant v = s.value(key);
    if (!v.isValid()) return def;
    return v.toString();
}

bool readBool(QSettings& s, const char* key, bool def) {
    const QVariant v = s.value(key);
    if (!v.isValid()) return def;
    const QString t = v.toString().trimmed().toLower();
    if (t == "true" || t == "1" || t == "yes" || t == "on") return true;
    if (t == "false" || t == "0" || t == "no" || t == "off") return false;
    rejected(key, v, "not a boolean", def ? "true" : "false");
    return def;
}

double readDouble(QSettings& s, const char* key, double def, double lo, double hi) {
    const QVariant v = s.value(key);
    if (!v.isValid()) return def;
    bool ok = false;
    const double d = v.toString().toDouble(&ok);
    if (!ok || !(d >= lo && d <= hi)) {
        rejected(key, v,
                 "expected a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
                 std::to_string(def));
        return def;
    }
    return d;
}

int readInt(QSettings& s, const char* key, int def, int lo, int hi) {
    const QVariant v = s.value(key);
    if (!v.isValid()) return def;
    bool ok = false;
    const int i = v.toString().toInt(&ok);
    if (!ok || i < lo || i > hi) {
        rejected(key, v,
                 "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
                 std::to_string(def));
        return def;
    }
    return i;
}

std::string readName(QSettings& s, const char* key, const std::string& def) {
    const QVariant v = s.value(key);
    if (!v.isValid()) return def;
    const std::string t = v.toString().trimmed().toStdString();
    if (t.empty()) {
        rejected(key, v, "empty", def);
        return def;
    }
    return t;
}

}  // namespace

AppSettings AppSettings::load(QSettings& s) {
    AppSettings a;
    const AppSettings d;  // defaults

    // Codec: must be a user-visible registered codec.
    {
        const QVariant v = s.value(keys::codec);
        if (v.isValid()) {
            const std::string name = v.toString().trimmed().toStdString();
            const CodecInfo* info = CodecRegistry::instance().find(name);
            if (info && !info->internal)
                a.codec = name;
            else
                rejected(keys::codec, v, "not a registered codec", d.codec);
        }
    }
    // Direction: 1, 2 or 3 and supported by the codec.
    {
        const QVariant v = s.value(keys::direction);
        if (v.isValid()) {
            bool ok = false;
            const int bits = v.toString().toInt(&ok);
            if (!ok || bits < 1 || bits > 3) {
                rejected(keys::direction, v, "expected 1, 2 or 3", "1");
            } else {
                a.direction = static_cast<CodecDir>(bits);
            }
        }
        const CodecInfo* info = CodecRegistry::instance().find(a.codec);
        if (info && !info->supports(a.direction)) {
            logWarning("Settings: codec " + a.codec + " does not support direction " +
                       toString(a.direction) + "; using horizontal");
            a.direction = CodecDir::Horizontal;
        }
    }

    a.cameraBackend = readName(s, keys::cameraBackend, d.cameraBackend);
    a.cameraId = readName(s, keys::cameraId, d.cameraId);
    a.projectorBackend = readName(s, keys::projectorBackend, d.projectorBackend);
    a.projectorId = readName(s, keys::projectorId, d.projectorId);
    a.shutterMs = readDouble(s, keys::shutter, d.shutterMs, 0.001, 10000.0);
    a.gain = readDouble(s, keys::gain, d.gain, 0.0, 1000.0);

    {
        const QVariant v = s.value(keys::triggerMode);
        if (v.isValid()) {
            const QString t = v.toString().trimmed().toLower();
            if (t == "software")
                a.triggerMode = TriggerMode::Software;
            else if (t == "hardware")
                a.triggerMode = TriggerMode::Hardware;
            else
                rejected(keys::triggerMode, v, "expected 'software' or 'hardware'", "software");
        }
    }
    a.triggerDelayMs = readInt(s, keys::triggerDelay, d.triggerDelayMs, 0, 10000);
    a.triggerShift = readInt(s, keys::triggerShift, d.triggerShift, 0, 1000);
    {
        const QVariant v = s.value(keys::acquisition);
        if (v.isValid()) {
            const QString t = v.toString().trimmed().toLower();
            if (t == "continuous")
                a.continuous = true;
            else if (t == "single")
                a.continuous = false;
            else
                rejected(keys::acquisition, v, "expected 'continuous' or 'single'", "continuous");
        }
    }
    a.writeFrames = readBool(s, keys::writeFrames, d.writeFrames);
    a.writeClouds = readBool(s, keys::writeClouds, d.writeClouds);
    a.outputFolder = readString(s, keys::outputFolder, defaultOutputFolder());
    if (a.outputFolder.trimmed().isEmpty()) a.outputFolder = defaultOutputFolder();
    a.calibrationPath = readString(s, keys::calibrationPath, QString());
    if (!a.calibrationPath.isEmpty() && !QFileInfo::exists(a.calibrationPath)) {
        rejected(keys::calibrationPath, a.calibrationPath, "file does not exist",
                 "the default rig's calibration");
        a.calibrationPath.clear();
    }
    a.updateClouds = readBool(s, keys::updateClouds, d.updateClouds);
    a.correctProjectorDistortion =
        readBool(s, keys::correctProjectorDistortion, d.correctProjectorDistortion);
    {
        const QVariant v = s.value(keys::colorBy);
        if (v.isValid()) {
            const QString t = v.toString().trimmed().toLower();
            if (t == "depth")
                a.colorByDepth = true;
            else if (t == "shading")
                a.colorByDepth = false;
            else
                rejected(keys::colorBy, v, "expected 'shading' or 'depth'", "shading");
        }
    }
    a.maxDisplayPoints = readInt(s, keys::maxDisplayPoints, d.maxDisplayPoints, 0, 100000000);
    return a;
}

void AppSettings::save(QSettings& s) const {
    s.setValue(keys::codec, QString::fromStdString(codec));
    s.setValue(keys::direction, static_cast<int>(direction));
    s.setValue(keys::cameraBackend, QString::fromStdString(cameraBackend));
    s.setValue(keys::cameraId, QString::fromStdString(cameraId));
    s.setValue(keys::shutter, shutterMs);
    s.setValue(keys::gain, gain);
    s.setValue(keys::projectorBackend, QString::fromStdString(projectorBackend));
    s.setValue(keys::projectorId, QString::fromStdString(projectorId));
    s.setValue(keys::triggerMode, triggerMode == TriggerMode::Hardware ? "hardware" : "software");
    s.setValue(keys::triggerDelay, triggerDelayMs);
    s.setValue(keys::triggerShift, triggerShift);
    s.setValue(keys::acquisition, continuous ? "continuous" : "single");
    s.setValue(keys::writeFrames, writeFrames);
    s.setValue(keys::writeClouds, writeClouds);
    s.setValue(keys::outputFolder, outputFolder);
    s.setValue(keys::calibrationPath, calibrationPath);
    s.setValue(keys::updateClouds, updateClouds);
    s.setValue(keys::correctProjectorDistortion, correctProjectorDistortion);
    s.setValue(keys::colorBy, colorByDepth ? "depth" : "shading");
    s.setValue(keys::maxDisplayPoints, maxDisplayPoints);
    s.sync();
}

std::string AppSettings::effectiveCalibrationPath() const {
    if (!calibrationPath.isEmpty()) return calibrationPath.toStdString();
    const std::string rig = defaultRigDir();
    if (rig.empty()) return {};
    for (const char* name : {"calibration.xml", "default_calibration.xml"}) {
        const std::filesystem::path p = std::filesystem::path(rig) / name;
        if (std::filesystem::exists(p)) return p.string();
    }
    return (std::filesystem::path(rig) / "calibration.xml").string();
}

std::unique_ptr<QSettings> openSettings() {
    return std::make_unique<QSettings>();
}

std::string defaultRigDir() {
    return sl::sim::defaultRigDir();
}

QString defaultOutputFolder() {
    QString docs = QStandardPaths::writableLocation(QStandardPaths::DocumentsLocation);
    if (docs.isEmpty()) docs = QDir::homePath();
    return QDir(docs).filePath("SLStudio");
}

}  // namespace sl::app
