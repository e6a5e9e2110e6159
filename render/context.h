#pragma once
// OpenGL context backends. All drawing code (renderer.h) is shared; only how the context is made
// differs:
//  - OffscreenContext: headless EGL, no display needed. Tries the EGL device platform
//    (EGL_EXT_platform_device: NVIDIA and other GPUs, preferring hardware devices), then Mesa's
//    surfaceless platform (EGL_PLATFORM_SURFACELESS_MESA: llvmpipe on CPU-only machines), then a
//    software EGL device, then the default display. Renders into the Renderer's own framebuffer
//    object (Renderer::render_image), so the context itself has no surface.
//  - WindowContext: a GLFW window for the interactive editor. Creates the window and context; the
//    editor owns the event loop and ImGui.
// Both request an OpenGL 4.1 core profile: 4.1 is the newest version macOS provides, and it has
// everything the renderer needs (texture buffers, transform feedback, instancing). A driver that
// cannot give 4.1 core yields cw::Error naming the version it found.
// This header includes no GL headers (the editor includes ImGui's own GL loader).
#include <memory>
#include <string>

struct GLFWwindow;

namespace cw {

struct GLVersion {
  int major = 4;
  int minor = 1;
};

// Human-readable description of the current context: "OpenGL 4.5 (Core Profile) Mesa 22.3.6 —
// llvmpipe (LLVM 15.0.6, 256 bits)". Requires a current context.
std::string current_gl_description();

// Throws cw::Error when the current context is older than `required` or is not a core/compatible
// context able to run the renderer. `where` prefixes the message ("EGL", "GLFW window").
void check_current_gl_version(const GLVersion& required, const std::string& where);

class OffscreenContext {
 public:
  enum class Platform { Auto, Device, Surfaceless, Default };

  struct Options {
    GLVersion version;                 // requested (and minimum accepted) core version
    Platform platform = Platform::Auto;  // Auto = the fallback order described above
  };

  // Creates and makes current a headless context. Throws cw::Error("EGL", "...") when no EGL
  // display/config/context can be made or the version is too old. $CAGEWARP_EGL_PLATFORM
  // ("device", "surfaceless", "default") overrides Options::platform when set.
  explicit OffscreenContext(const Options& options);
  OffscreenContext();
  ~OffscreenContext();
  OffscreenContext(const OffscreenContext&) = delete;
  OffscreenContext& operator=(const OffscreenContext&) = delete;

  void make_current();
  // Which EGL platform was used: "device (NVIDIA ...)", "surfaceless", "default".
  const std::string& platform_name() const;
  // GL_VERSION / GL_RENDERER of the context.
  const std::string& description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class WindowContext {
 public:
  struct Options {
    std::string title = "cagewarp";
    int width = 1600;   // window size in screen coordinates
    int height = 1000;
    GLVersion version;
    bool vsync = true;
    int msaa_samples = 4;  // of the default framebuffer
  };

  // Initialises GLFW (once per process), creates a window with a 4.1 core context and makes it
  // current. Throws cw::Error("GLFW", "...") when there is no display ("no display: set DISPLAY or
  // use `cagewarp render` for headless rendering") or the context is too old.
  explicit WindowContext(const Options& options);
  WindowContext();
  ~WindowContext();  // destroys the window; terminates GLFW after the last window
  WindowContext(const WindowContext&) = delete;
  WindowContext& operator=(const WindowContext&) = delete;

  GLFWwindow* window() const;  // for ImGui_ImplGlfw_InitForOpenGL and input callbacks
  void make_current();
  bool should_close() const;
  void swap_buffers();
  void poll_events();
  void wait_events(double timeout_seconds);  // sleeps until input or timeout (idle editor)
  // Framebuffer size in pixels (differs from window size on HiDPI displays).
  void framebuffer_size(int& width, int& height) const;
  // Content scale (HiDPI factor) for sizing UI fonts.
  float content_scale() const;
  const std::string& description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cw
