#include <algorithm>

#include "devices/camera.h"
#include "devices/projector.h"

namespace sl {

namespace {
template <class Backend>
const Backend* findByName(const std::vector<Backend>& list, const std::string& name) {
    for (const auto& b : list)
        if (b.name == name) return &b;
    return nullptr;
}
template <class Backend>
std::vector<std::string> namesOf(const std::vector<Backend>& list) {
    std::vector<std::string> out;
    for (const auto& b : list) out.push_back(b.name);
    return out;
}
}  // namespace

CameraRegistry& CameraRegistry::instance() {
    static CameraRegistry registry;
    return registry;
}

bool CameraRegistry::add(CameraBackend backend) {
    if (!findByName(backends_, backend.name)) backends_.push_back(std::move(backend));
    return true;
}

const CameraBackend* CameraRegistry::find(const std::string& name) const {
    return findByName(backends_, name);
}

std::vector<std::string> CameraRegistry::names() const { return namesOf(backends_); }

std::vector<CameraInfo> CameraRegistry::enumerateAll() const {
    std::vector<CameraInfo> all;
    for (const auto& b : backends_) {
        if (!b.enumerate) continue;
        try {
            auto list = b.enumerate();
            all.insert(all.end(), list.begin(), list.end());
        } catch (const std::exception&) {
            // A backend whose bus cannot be enumerated simply lists no cameras.
        }
    }
    return all;
}

std::unique_ptr<Camera> CameraRegistry::create(const std::string& backend, const std::string& id,
                                               TriggerMode mode) const {
    const CameraBackend* b = find(backend);
    if (!b) throw DeviceError("unknown camera backend '" + backend + "'");
    std::unique_ptr<Camera> cam = b->create(id, mode);
    if (!cam) throw DeviceError("camera backend '" + backend + "' could not open '" + id + "'");
    return cam;
}

ProjectorRegistry& ProjectorRegistry::instance() {
    static ProjectorRegistry registry;
    return registry;
}

bool ProjectorRegistry::add(ProjectorBackend backend) {
    if (!findByName(backends_, backend.name)) backends_.push_back(std::move(backend));
    return true;
}

const ProjectorBackend* ProjectorRegistry::find(const std::string& name) const {
    return findByName(backends_, name);
}

std::vector<std::string> ProjectorRegistry::names() const { return namesOf(backends_); }

std::vector<ProjectorInfo> ProjectorRegistry::enumerateAll() const {
    std::vector<ProjectorInfo> all;
    for (const auto& b : backends_) {
        if (!b.enumerate) continue;
        try {
            auto list = b.enumerate();
            all.insert(all.end(), list.begin(), list.end());
        } catch (const std::exception&) {
        }
    }
    return all;
}

std::unique_ptr<Projector> ProjectorRegistry::create(const std::string& backend,
                                                     const std::string& id) const {
    const ProjectorBackend* b = find(backend);
    if (!b) throw DeviceError("unknown projector backend '" + backend + "'");
    std::unique_ptr<Projector> p = b->create(id);
    if (!p) throw DeviceError("projector backend '" + backend + "' could not open '" + id + "'");
    return p;
}

}  // namespace sl
