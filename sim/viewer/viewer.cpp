#include "viewer.h"

#include <GLFW/glfw3.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>

#include "hdc/error.h"
#include "video.h"

namespace hdc::sim {

namespace {
constexpr double kSlow = 0.25;           // slow-motion speed
constexpr double kMaxBehind = 1.0;       // [s] behind the wall clock: the clock slips instead of catching up
constexpr double kMinFrameGap = 0.25;    // [s] a frame at least this often, even when behind
const char* const kKeysHelp = "space pause   right arrow step   S slow motion   Esc quit";  // MuJoCo's font is ASCII

// Software OpenGL (Mesa's llvmpipe under Xvfb or without a GPU): multisampling, shadows and
// reflections cost most of a frame there, as in the video.
bool software_gl() {
  using GetString = const unsigned char* (*)(unsigned);
  const auto get = reinterpret_cast<GetString>(glfwGetProcAddress("glGetString"));
  const unsigned char* r = get ? get(0x1F01 /* GL_RENDERER */) : nullptr;
  if (!r) return false;
  const std::string renderer(reinterpret_cast<const char*>(r));
  for (const char* sw : {"llvmpipe", "softpipe", "swrast", "Software"})
    if (renderer.find(sw) != std::string::npos) return true;
  return false;
}

bool have_display() {
  const char* x = std::getenv("DISPLAY");
  const char* wl = std::getenv("WAYLAND_DISPLAY");
  return (x && *x) || (wl && *wl);
}
}  // namespace

Viewer::Viewer(const mjModel* m, const ViewerOptions& options) : opt_(options) {
  if (!have_display())
    throw Error(Status::IO, "--viewer needs a display (DISPLAY is not set); use --video F.mp4 to render offscreen");
  if (!glfwInit()) {
    const char* x = std::getenv("DISPLAY");
    throw Error(Status::IO, std::string("--viewer: cannot open the display '") + (x ? x : "") + "' (GLFW)");
  }
  bool software = false;
  for (int samples : {4, 0}) {  // a second window without multisampling where GL is software
    glfwWindowHint(GLFW_SAMPLES, samples);
    window_ = glfwCreateWindow(opt_.width, opt_.height, "hdc-track", nullptr, nullptr);
    if (!window_) {
      glfwTerminate();
      throw Error(Status::IO, "--viewer: cannot open an OpenGL window on the display");
    }
    glfwMakeContextCurrent(window_);
    software = software_gl();
    if (!software || samples == 0) break;
    glfwDestroyWindow(window_);
  }
  glfwSwapInterval(0);  // frame() paces to the wall clock itself; vsync would add its own wait
  glfwSetWindowUserPointer(window_, &keys_);
  glfwSetKeyCallback(window_, on_key);

  mjv_defaultScene(&scn_);
  mjv_defaultCamera(&cam_);
  mjv_defaultOption(&vopt_);
  mjr_defaultContext(&con_);
  mjv_makeScene(m, &scn_, 2000);
  if (software) {
    scn_.flags[mjRND_SHADOW] = 0;
    scn_.flags[mjRND_REFLECTION] = 0;
  }
  mjr_makeContext(m, &con_, mjFONTSCALE_150);
  mjr_setBuffer(mjFB_WINDOW, &con_);
  cam_.type = mjCAMERA_TRACKING;
  cam_.trackbodyid = m->nbody > 1 ? 1 : 0;  // the robot's root
  cam_.distance = opt_.distance;
  cam_.azimuth = opt_.azimuth;
  cam_.elevation = opt_.elevation;
}

Viewer::~Viewer() {
  mjr_freeContext(&con_);
  mjv_freeScene(&scn_);
  if (window_) glfwDestroyWindow(window_);
  glfwTerminate();
}

void Viewer::on_key(GLFWwindow* w, int key, int, int action, int) {
  if (action != GLFW_PRESS && action != GLFW_REPEAT) return;
  Keys& k = *static_cast<Keys*>(glfwGetWindowUserPointer(w));
  switch (key) {
    case GLFW_KEY_SPACE:
      if (action == GLFW_PRESS) {
        k.paused = !k.paused;
        k.steps = 0;
      }
      break;
    case GLFW_KEY_RIGHT:
      if (k.paused) ++k.steps;  // one tick per press; held down it repeats
      break;
    case GLFW_KEY_S:
      if (action == GLFW_PRESS) k.slow = !k.slow;
      break;
    case GLFW_KEY_ESCAPE:
      k.quit = true;
      break;
    default:
      break;
  }
}

void Viewer::poll() {
  glfwPollEvents();
  if (keys_.quit || glfwWindowShouldClose(window_)) throw ViewerClosed{time_};
}

void Viewer::render(const ViewerStatus& s) {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  const mjrRect viewport = {0, 0, w, h};
  mjr_render(viewport, &scn_, &con_);
  char values[256];
  std::snprintf(values, sizeof values, "%s\n%.2f / %.2f s\n%s\n%.0f mm\n%.2f ms\n%s%s", s.name.c_str(), s.time,
                s.duration, s.result.empty() ? (s.tracking ? "so far" : "FAILED") : s.result.c_str(),
                1000.0 * s.error_m, s.tick_ms, !s.result.empty() ? "ended" : keys_.paused ? "paused" : "running",
                keys_.slow ? ", 1/4 speed" : "");
  mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, "motion\ntime\nsuccess\nerror\npolicy tick\n", values, &con_);
  mjr_overlay(mjFONT_NORMAL, mjGRID_BOTTOMLEFT, viewport, kKeysHelp, nullptr, &con_);
}

void Viewer::draw(const ViewerStatus& s) {
  render(s);
  glfwSwapBuffers(window_);
}

void Viewer::frame(const mjModel* m, mjData* d, const Eigen::Ref<const Eigen::Matrix3Xd>& ref_bodies,
                   const ViewerStatus& status) {
  time_ = status.time;
  mjv_updateScene(m, d, &vopt_, nullptr, &cam_, mjCAT_ALL, &scn_);
  add_reference_ghosts(scn_, ref_bodies, opt_.ghost_radius);  // the video's ghosts
  poll();
  // Paused: redraw (the overlay says so, resizes repaint) until a step or unpause.
  while (keys_.paused && keys_.steps == 0) {
    draw(status);
    glfwWaitEventsTimeout(0.05);
    poll();
    next_wall_ = -1;  // the clock restarts after the pause
  }
  if (keys_.steps > 0) --keys_.steps;
  // This tick is due at next_wall_. Behind the clock (slow frames), ticks go on undrawn to catch
  // up, with a frame at least every kMinFrameGap; far behind (a slow policy), the clock slips.
  const double now = glfwGetTime();
  if (next_wall_ < 0 || now > next_wall_ + kMaxBehind) next_wall_ = now;
  if (now <= next_wall_ + opt_.tick_seconds || now >= last_draw_ + kMinFrameGap) {
    draw(status);
    last_draw_ = glfwGetTime();
  }
  next_wall_ += opt_.tick_seconds / (keys_.slow ? kSlow : 1.0);
  const double wait = next_wall_ - glfwGetTime();
  if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
}

void Viewer::hold(const ViewerStatus& status) {
  try {
    for (;;) {
      draw(status);
      glfwWaitEventsTimeout(0.1);
      poll();
    }
  } catch (const ViewerClosed&) {
  }
}

void Viewer::write_screenshot(const ViewerStatus& status, const std::string& path) {
  render(status);
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  std::vector<unsigned char> rgb(static_cast<size_t>(w) * h * 3);
  mjr_readPixels(rgb.data(), nullptr, {0, 0, w, h}, &con_);
  glfwSwapBuffers(window_);
  std::ofstream out(path, std::ios::binary);
  out << "P6\n" << w << " " << h << "\n255\n";
  for (int y = h - 1; y >= 0; --y)  // OpenGL's rows run bottom-up, PPM's top-down
    out.write(reinterpret_cast<const char*>(&rgb[static_cast<size_t>(y) * w * 3]), static_cast<std::streamsize>(w) * 3);
  if (!out.flush()) throw Error(Status::IO, "cannot write screenshot '" + path + "'");
}

}  // namespace hdc::sim
