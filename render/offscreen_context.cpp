// Headless OpenGL through EGL: device platform (GPUs) -> Mesa surfaceless (llvmpipe) -> software
// device -> default display. No surface: the renderer draws into its own framebuffer object.
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/base/error.h"
#include "render/context.h"
#include "render/gl_common.h"

namespace cw {

namespace {

const char* egl_error_name(EGLint e) {
  switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: return "EGL error";
  }
}

bool has_extension(const char* list, const char* name) {
  if (!list) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)); p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

struct Candidate {
  EGLDisplay display;
  std::string name;
};

struct Created {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  std::string platform;
  std::string description;
};

}  // namespace

struct OffscreenContext::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  std::string platform;
  std::string description;
};

static OffscreenContext::Platform platform_from_env(OffscreenContext::Platform fallback) {
  const char* env = std::getenv("CAGEWARP_EGL_PLATFORM");
  if (!env || !*env) return fallback;
  const std::string s = env;
  if (s == "device") return OffscreenContext::Platform::Device;
  if (s == "surfaceless") return OffscreenContext::Platform::Surfaceless;
  if (s == "default") return OffscreenContext::Platform::Default;
  if (s == "auto") return OffscreenContext::Platform::Auto;
  throw Error("CAGEWARP_EGL_PLATFORM", "unknown EGL platform '" + s + "' (use device, surfaceless, default or auto)");
}

// Displays to try, in order.
static std::vector<Candidate> candidate_displays(OffscreenContext::Platform platform) {
  using P = OffscreenContext::Platform;
  std::vector<Candidate> hardware, software, surfaceless, fallback;
  const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto get_platform_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));

  if ((platform == P::Auto || platform == P::Device) && get_platform_display &&
      has_extension(client_ext, "EGL_EXT_platform_device")) {
    auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto query_device_string =
        reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
    EGLint count = 0;
    if (query_devices && query_devices(0, nullptr, &count) && count > 0) {
      std::vector<EGLDeviceEXT> devices(static_cast<size_t>(count));
      query_devices(count, devices.data(), &count);
      for (EGLint i = 0; i < count; ++i) {
        const char* dev_ext = query_device_string ? query_device_string(devices[i], EGL_EXTENSIONS) : nullptr;
        const bool is_software = has_extension(dev_ext, "EGL_MESA_device_software");
        EGLDisplay d = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        if (d == EGL_NO_DISPLAY) continue;
        const std::string name = std::string("device #") + std::to_string(i) + (is_software ? " (software)" : "");
        (is_software ? software : hardware).push_back({d, name});
      }
    }
  }
  if ((platform == P::Auto || platform == P::Surfaceless) && get_platform_display &&
      has_extension(client_ext, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay d = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (d != EGL_NO_DISPLAY) surfaceless.push_back({d, "surfaceless"});
  }
  if (platform == P::Auto || platform == P::Default) {
    EGLDisplay d = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    if (d != EGL_NO_DISPLAY) fallback.push_back({d, "default"});
  }
  std::vector<Candidate> all;
  for (auto* list : {&hardware, &surfaceless, &software, &fallback}) all.insert(all.end(), list->begin(), list->end());
  return all;
}

// Failure paths leave the display initialised: EGL displays are shared process-wide, and terminating
// one would break other live contexts on it.
// Creates a context of exactly `version` core; on failure, probes which version is available so the
// error can say what was found.
static bool try_display(const Candidate& c, const GLVersion& version, Created& out, std::string& why) {
  EGLint major = 0, minor = 0;
  if (!eglInitialize(c.display, &major, &minor)) {
    why += c.name + ": eglInitialize failed (" + egl_error_name(eglGetError()) + "); ";
    return false;
  }
  const char* ext = eglQueryString(c.display, EGL_EXTENSIONS);
  if (!has_extension(ext, "EGL_KHR_surfaceless_context")) {
    why += c.name + ": no EGL_KHR_surfaceless_context; ";
    return false;
  }
  if (!eglBindAPI(EGL_OPENGL_API)) {
    why += c.name + ": desktop OpenGL not supported; ";
    return false;
  }
  // No surface is ever created, but EGL's default EGL_SURFACE_TYPE is EGL_WINDOW_BIT, which
  // headless platforms do not offer: ask for pbuffer configs, then any, then no config at all.
  const EGLint pbuffer_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                    EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_NONE};
  const EGLint any_attribs[] = {EGL_SURFACE_TYPE, EGL_DONT_CARE, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint num_configs = 0;
  if (!eglChooseConfig(c.display, pbuffer_attribs, &config, 1, &num_configs) || num_configs < 1) {
    num_configs = 0;
    if (!eglChooseConfig(c.display, any_attribs, &config, 1, &num_configs) || num_configs < 1) {
      if (!has_extension(ext, "EGL_KHR_no_config_context")) {
        why += c.name + ": no OpenGL-capable EGL config; ";
        return false;
      }
      config = EGL_NO_CONFIG_KHR;
    }
  }
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, version.major, EGL_CONTEXT_MINOR_VERSION,
                                    version.minor, EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                    EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  EGLContext ctx = eglCreateContext(c.display, config, EGL_NO_CONTEXT, context_attribs);
  if (ctx == EGL_NO_CONTEXT) {
    // Probe what the driver does offer, for a useful message.
    std::string found = "unknown version";
    EGLContext probe = eglCreateContext(c.display, config, EGL_NO_CONTEXT, nullptr);
    if (probe != EGL_NO_CONTEXT) {
      if (eglMakeCurrent(c.display, EGL_NO_SURFACE, EGL_NO_SURFACE, probe)) {
        const GLubyte* v = glGetString(GL_VERSION);
        if (v) found = reinterpret_cast<const char*>(v);
        eglMakeCurrent(c.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      }
      eglDestroyContext(c.display, probe);
    }
    why += c.name + ": no OpenGL " + std::to_string(version.major) + "." + std::to_string(version.minor) +
           " core context (driver offers " + found + "); ";
    return false;
  }
  if (!eglMakeCurrent(c.display, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
    why += c.name + ": eglMakeCurrent failed (" + egl_error_name(eglGetError()) + "); ";
    eglDestroyContext(c.display, ctx);
    return false;
  }
  try {
    check_current_gl_version(version, "EGL " + c.name);
  } catch (const Error& e) {
    why += std::string(e.what()) + "; ";
    eglMakeCurrent(c.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(c.display, ctx);
    return false;
  }
  out.display = c.display;
  out.context = ctx;
  out.platform = c.name;
  out.description = current_gl_description();
  return true;
}

OffscreenContext::OffscreenContext() : OffscreenContext(Options{}) {}

OffscreenContext::OffscreenContext(const Options& options) : impl_(std::make_unique<Impl>()) {
  const Platform platform = platform_from_env(options.platform);
  const std::vector<Candidate> candidates = candidate_displays(platform);
  if (candidates.empty())
    throw Error("EGL", "no EGL display available for headless rendering (is libEGL / Mesa installed?)");
  std::string why;
  for (const auto& c : candidates) {
    Created made;
    if (try_display(c, options.version, made, why)) {
      impl_->display = made.display;
      impl_->context = made.context;
      impl_->platform = made.platform;
      impl_->description = made.description;
      return;
    }
  }
  if (why.size() >= 2) why.resize(why.size() - 2);
  throw Error("EGL", "cannot create a headless OpenGL " + std::to_string(options.version.major) + "." +
                         std::to_string(options.version.minor) + " core context: " + why);
}

OffscreenContext::~OffscreenContext() {
  if (impl_->display != EGL_NO_DISPLAY) {
    eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (impl_->context != EGL_NO_CONTEXT) eglDestroyContext(impl_->display, impl_->context);
    // Displays are shared per device/platform within a process; terminating would invalidate other
    // live contexts on the same display, so it is left to process exit (eglReleaseThread frees ours).
    eglReleaseThread();
  }
}

void OffscreenContext::make_current() {
  if (!eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl_->context))
    throw Error("EGL", std::string("eglMakeCurrent failed (") + egl_error_name(eglGetError()) + ")");
}

const std::string& OffscreenContext::platform_name() const { return impl_->platform; }
const std::string& OffscreenContext::description() const { return impl_->description; }

}  // namespace cw
