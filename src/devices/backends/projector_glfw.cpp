// Projector backend "glfw": a borderless full-screen window on one monitor (the projector's
// screen), OpenGL 3.3 core profile. Each uploaded pattern becomes one R8 texture (no per-pattern
// framebuffers); displayPattern binds it, draws one full-screen triangle pair and waits until
// the frame is on screen (swap with vsync + glFinish), so a capture triggered afterwards sees it.
// All calls must come from one thread (the scan worker's); GLFW is initialised on first use.
#include <GL/glew.h>
#include <GLFW/glfw3.h>

#include <mutex>
#include <string>

#include "devices/projector.h"

namespace sl {
namespace {

bool initGlfw() {
    static std::once_flag once;
    static bool ok = false;
    std::call_once(once, [] { ok = glfwInit() == GLFW_TRUE; });
    return ok;
}

const char* kVertex = R"(#version 330 core
out vec2 uv;
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    uv = vec2(p.x, p.y) * 0.5;           // pattern row 0 at the top of the screen
    gl_Position = vec4(p.x * 2.0 - 1.0, 1.0 - p.y * 2.0, 0.0, 1.0);
})";
const char* kFragment = R"(#version 330 core
in vec2 uv;
out vec4 color;
uniform sampler2D pattern;
void main() { color = vec4(vec3(texture(pattern, uv * 2.0).r), 1.0); })";

GLuint compile(GLenum type, const char* src) {
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &src, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) throw DeviceError("GLFW projector: shader compilation failed");
    return s;
}

class ProjectorGlfw : public Projector {
public:
    explicit ProjectorGlfw(int monitorIndex) : index_(monitorIndex) {
        if (!initGlfw()) throw DeviceError("GLFW projector: no display (glfwInit failed)");
        int count = 0;
        GLFWmonitor** monitors = glfwGetMonitors(&count);
        if (monitorIndex < 0 || monitorIndex >= count)
            throw DeviceError("GLFW projector: screen " + std::to_string(monitorIndex) +
                              " does not exist (" + std::to_string(count) + " screens)");
        const GLFWvidmode* mode = glfwGetVideoMode(monitors[monitorIndex]);
        int mx = 0, my = 0;
        glfwGetMonitorPos(monitors[monitorIndex], &mx, &my);
        size_ = cv::Size(mode->width, mode->height);
        glfwDefaultWindowHints();
        glfwWindowHint(GLFW_DECORATED, GLFW_FALSE);
        glfwWindowHint(GLFW_FLOATING, GLFW_TRUE);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
        glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
        window_ = glfwCreateWindow(size_.width, size_.height, "SLStudio projector", nullptr, nullptr);
        if (!window_) throw DeviceError("GLFW projector: cannot create an OpenGL 3.3 window");
        glfwSetWindowPos(window_, mx, my);
        glfwMakeContextCurrent(window_);
        glfwSwapInterval(1);
        glewExperimental = GL_TRUE;
        if (glewInit() != GLEW_OK) throw DeviceError("GLFW projector: cannot load OpenGL");
        glGetError();  // GLEW may leave an error behind with core profiles
        program_ = glCreateProgram();
        const GLuint vs = compile(GL_VERTEX_SHADER, kVertex), fs = compile(GL_FRAGMENT_SHADER, kFragment);
        glAttachShader(program_, vs);
        glAttachShader(program_, fs);
        glLinkProgram(program_);
        glDeleteShader(vs);
        glDeleteShader(fs);
        glGenVertexArrays(1, &vao_);
        displayBlack();
    }
    ~ProjectorGlfw() override {
        if (!window_) return;
        glfwMakeContextCurrent(window_);
        if (!textures_.empty()) glDeleteTextures(static_cast<GLsizei>(textures_.size()), textures_.data());
        if (direct_) glDeleteTextures(1, &direct_);
        glDeleteVertexArrays(1, &vao_);
        glDeleteProgram(program_);
        glfwDestroyWindow(window_);
    }

    ProjectorInfo info() const override {
        return {"glfw", std::to_string(index_),
                "Screen " + std::to_string(index_) + ": " + std::to_string(size_.width) + "x" +
                    std::to_string(size_.height)};
    }
    cv::Size screenSize() const override { return size_; }

    void setPatterns(const std::vector<cv::Mat>& patterns) override {
        glfwMakeContextCurrent(window_);
        if (!textures_.empty()) glDeleteTextures(static_cast<GLsizei>(textures_.size()), textures_.data());
        textures_.assign(patterns.size(), 0);
        glGenTextures(static_cast<GLsizei>(textures_.size()), textures_.data());
        for (size_t i = 0; i < patterns.size(); ++i) upload(textures_[i], patterns[i]);
    }
    void displayPattern(int index) override {
        if (index < 0 || index >= static_cast<int>(textures_.size()))
            throw DeviceError("GLFW projector: pattern " + std::to_string(index) + " not uploaded (" +
                              std::to_string(textures_.size()) + " patterns)");
        draw(textures_[index]);
    }
    void displayBlack() override { clear(0.f); }
    void displayWhite() override { clear(1.f); }
    void displayImage(const cv::Mat& image) override {
        glfwMakeContextCurrent(window_);
        if (!direct_) glGenTextures(1, &direct_);
        upload(direct_, image);
        draw(direct_);
    }

    // For tests: the pixels of the frame that was last presented (read before the swap).
    cv::Mat lastFrame() const { return last_.clone(); }

private:
    void upload(GLuint tex, const cv::Mat& image) {
        cv::Mat grey;
        if (image.channels() == 3 || image.channels() == 4) {
            cv::extractChannel(image, grey, 0);
        } else {
            grey = image;
        }
        if (grey.type() != CV_8U || grey.size() != size_)
            throw DeviceError("GLFW projector: patterns must be 8-bit images of " +
                              std::to_string(size_.width) + "x" + std::to_string(size_.height));
        const cv::Mat c = grey.isContinuous() ? grey : grey.clone();
        glBindTexture(GL_TEXTURE_2D, tex);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, c.cols, c.rows, 0, GL_RED, GL_UNSIGNED_BYTE, c.data);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    }
    void present() {
        last_.create(size_, CV_8U);
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
        glReadBuffer(GL_BACK);
        glReadPixels(0, 0, size_.width, size_.height, GL_RED, GL_UNSIGNED_BYTE, last_.data);
        cv::flip(last_, last_, 0);  // GL rows run bottom-up
        glfwSwapBuffers(window_);
        glFinish();
        glfwPollEvents();
        if (glfwWindowShouldClose(window_)) throw DeviceError("GLFW projector: window was closed");
    }
    void draw(GLuint tex) {
        glfwMakeContextCurrent(window_);
        glViewport(0, 0, size_.width, size_.height);
        glUseProgram(program_);
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, tex);
        glUniform1i(glGetUniformLocation(program_, "pattern"), 0);
        glBindVertexArray(vao_);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        present();
    }
    void clear(float level) {
        glfwMakeContextCurrent(window_);
        glClearColor(level, level, level, 1.f);
        glClear(GL_COLOR_BUFFER_BIT);
        present();
    }

    int index_;
    cv::Size size_;
    GLFWwindow* window_ = nullptr;
    GLuint program_ = 0, vao_ = 0, direct_ = 0;
    std::vector<GLuint> textures_;
    cv::Mat last_;
};

std::vector<ProjectorInfo> enumerateGlfw() {
    std::vector<ProjectorInfo> out;
    if (!initGlfw()) return out;
    int count = 0;
    GLFWmonitor** monitors = glfwGetMonitors(&count);
    for (int i = 0; i < count; ++i) {
        const GLFWvidmode* m = glfwGetVideoMode(monitors[i]);
        out.push_back({"glfw", std::to_string(i),
                       "Screen " + std::to_string(i) + ": " + std::to_string(m->width) + "x" +
                           std::to_string(m->height)});
    }
    return out;
}

std::unique_ptr<Projector> createGlfw(const std::string& id) {
    int index = 0;
    try {
        size_t pos = 0;
        index = std::stoi(id, &pos);
        if (pos != id.size()) throw std::invalid_argument(id);
    } catch (const std::exception&) {
        throw DeviceError("GLFW projector: screen id '" + id + "' is not a number");
    }
    return std::make_unique<ProjectorGlfw>(index);
}

}  // namespace

// Reads back what the GLFW projector presented last (empty for other projectors). Tests use it.
cv::Mat glfwProjectorLastFrame(const Projector& p) {
    const auto* g = dynamic_cast<const ProjectorGlfw*>(&p);
    return g ? g->lastFrame() : cv::Mat();
}

SL_REGISTER_PROJECTOR_BACKEND("glfw", "OpenGL window on a second screen (GLFW)", enumerateGlfw,
                              createGlfw);

}  // namespace sl
