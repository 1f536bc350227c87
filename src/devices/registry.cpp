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
// The first registration of a name wins.
template <class Backend>
void addUnique(std::vector<Backend>& list, Backend backend) {
    if (!findByName(list, backend.name)) list.push_back(std::move(backend));
}
// Every backend's devices; a backend whose bus cannot be enumerated simply lists none.
template <class Info, class Backend>
std::vector<Info> enumerateEvery(const std::vector<Backend>& list) {
    std::vector<Info> all;
    for (const auto& b : list) {
        if (!b.enumerate) continue;
        try {
            auto found = b.enumerate();
            all.insert(all.end(), found.begin(), found.end());
        } catch (const std::exception&) {
        }
    }
    return all;
}
// Opens device `id` of backend `backend` (`kind`: "camera" / "projector" for the messages).
template <class Backend, class... Args>
auto openWith(const std::vector<Backend>& list, const char* kind, const std::string& backend,
              const std::string& id, Args... args) {
    const Backend* b = findByName(list, backend);
    if (!b) throw DeviceError(std::string("unknown ") + kind + " backend '" + backend + "'");
    auto device = b->create(id, args...);
    if (!device) throw DeviceError(std::string(kind) + " backend '" + backend + "' could not open '" + id + "'");
    return device;
}
}  // namespace

CameraRegistry& CameraRegistry::instance() {
    static CameraRegistry registry;
    return registry;
}

bool CameraRegistry::add(CameraBackend backend) {
    addUnique(backends_, std::move(backend));
    return true;
}

const CameraBackend* CameraRegistry::find(const std::string& name) const {
    return findByName(backends_, name);
}

std::vector<std::string> CameraRegistry::names() const { return namesOf(backends_); }

std::vector<CameraInfo> CameraRegistry::enumerateAll() const { return enumerateEvery<CameraInfo>(backends_); }

std::unique_ptr<Camera> CameraRegistry::create(const std::string& backend, const std::string& id,
                                               TriggerMode mode) const {
    return openWith(backends_, "camera", backend, id, mode);
}

ProjectorRegistry& ProjectorRegistry::instance() {
    static ProjectorRegistry registry;
    return registry;
}

bool ProjectorRegistry::add(ProjectorBackend backend) {
    addUnique(backends_, std::move(backend));
    return true;
}

const ProjectorBackend* ProjectorRegistry::find(const std::string& name) const {
    return findByName(backends_, name);
}

std::vector<std::string> ProjectorRegistry::names() const { return namesOf(backends_); }

std::vector<ProjectorInfo> ProjectorRegistry::enumerateAll() const {
    return enumerateEvery<ProjectorInfo>(backends_);
}

std::unique_ptr<Projector> ProjectorRegistry::create(const std::string& backend,
                                                     const std::string& id) const {
    return openWith(backends_, "projector", backend, id);
}

}  // namespace sl
