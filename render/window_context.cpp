// Interactive OpenGL through a GLFW window (the editor). GLFW_INCLUDE_NONE: GL comes from
// gl_common.h here, and ImGui's loader in the editor, without clashes.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <cstdlib>
#include <string>

#include "core/base/error.h"
#include "render/context.h"
#include "render/gl_common.h"

namespace cw {

namespace {
int g_window_count = 0;
std::string g_last_glfw_error;

void on_glfw_error(int, const char* description) { g_last_glfw_error = description ? description : ""; }
}  // namespace

struct WindowContext::Impl {
  GLFWwindow* window = nullptr;
  std::string description;
};

WindowContext::WindowContext() : WindowContext(Options{}) {}

WindowContext::WindowContext(const Options& options) : impl_(std::make_unique<Impl>()) {
  glfwSetErrorCallback(on_glfw_error);
  if (g_window_count == 0) {
    const char* display = std::getenv("DISPLAY");
    const char* wayland = std::getenv("WAYLAND_DISPLAY");
    g_last_glfw_error.clear();
    if (!glfwInit()) {
      const bool no_display = (!display || !*display) && (!wayland || !*wayland);
      throw Error("GLFW", (no_display ? std::string("no display (set DISPLAY or WAYLAND_DISPLAY, or use "
                                                    "`cagewarp render` for headless rendering)")
                                      : std::string("cannot initialise the window system")) +
                              (g_last_glfw_error.empty() ? "" : ": " + g_last_glfw_error));
    }
  }
  glfwDefaultWindowHints();
  // 4.1 core + forward compatible: the newest profile macOS offers, and enough for the renderer.
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, options.version.major);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, options.version.minor);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_SAMPLES, options.msaa_samples);
  glfwWindowHint(GLFW_SCALE_TO_MONITOR, GLFW_TRUE);
  g_last_glfw_error.clear();
  impl_->window = glfwCreateWindow(options.width, options.height, options.title.c_str(), nullptr, nullptr);
  if (!impl_->window) {
    const std::string why = g_last_glfw_error;
    if (g_window_count == 0) glfwTerminate();
    throw Error("GLFW", "cannot create a window with an OpenGL " + std::to_string(options.version.major) + "." +
                            std::to_string(options.version.minor) + " core context" +
                            (why.empty() ? "" : ": " + why));
  }
  ++g_window_count;
  glfwMakeContextCurrent(impl_->window);
  glfwSwapInterval(options.vsync ? 1 : 0);
  try {
    check_current_gl_version(options.version, "GLFW window");
  } catch (...) {
    glfwDestroyWindow(impl_->window);
    if (--g_window_count == 0) glfwTerminate();
    throw;
  }
  impl_->description = current_gl_description();
}

WindowContext::~WindowContext() {
  if (impl_->window) {
    glfwDestroyWindow(impl_->window);
    if (--g_window_count == 0) glfwTerminate();
  }
}

GLFWwindow* WindowContext::window() const { return impl_->window; }
void WindowContext::make_current() { glfwMakeContextCurrent(impl_->window); }
bool WindowContext::should_close() const { return glfwWindowShouldClose(impl_->window); }
void WindowContext::swap_buffers() { glfwSwapBuffers(impl_->window); }
void WindowContext::poll_events() { glfwPollEvents(); }
void WindowContext::wait_events(double timeout_seconds) { glfwWaitEventsTimeout(timeout_seconds); }
void WindowContext::framebuffer_size(int& width, int& height) const {
  glfwGetFramebufferSize(impl_->window, &width, &height);
}
float WindowContext::content_scale() const {
  float sx = 1.0f, sy = 1.0f;
  glfwGetWindowContentScale(impl_->window, &sx, &sy);
  return sx > sy ? sx : sy;
}
const std::string& WindowContext::description() const { return impl_->description; }

}  // namespace cw
