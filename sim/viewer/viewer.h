// viewer.h — a live MuJoCo window (GLFW) for hdc-track --viewer: the robot, the reference as
// ghost spheres (as in the video), an overlay (time, success so far, tracking error, policy tick)
// and keys: space pause, → one step while paused, S slow motion (1/4 speed), Esc or closing the
// window quits. Frames are paced to the wall clock. Built only when GLFW is found (HDC_HAVE_VIEWER);
// kept out of hdc_sim so that only hdc-track links GLFW next to the video's OSMesa.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

struct GLFWwindow;

namespace hdc::sim {

struct ViewerOptions {
  int width = 1280, height = 720;
  double tick_seconds = 0.02;  // simulated time between frame() calls (the control period)
  double distance = 3.0, azimuth = 140.0, elevation = -15.0;
  double ghost_radius = 0.035;
};

// What the overlay shows.
struct ViewerStatus {
  std::string name;       // the motion
  double time = 0;        // sim time [s]
  double duration = 0;    // what will be tracked [s]
  bool tracking = true;   // no failure so far
  double error_m = 0;     // mean body-position error of this frame [m]
  double tick_ms = 0;     // the last policy tick's wall time [ms]
  std::string result;     // set once the run has ended ("tracked", "FAILED ...")
};

// Thrown by frame() and hold() when the user closed the window or pressed Esc.
struct ViewerClosed {
  double time = 0;  // sim time at the close
};

class Viewer {
 public:
  // Opens the window. Throws hdc::Error(IO) when there is no display or GLFW / OpenGL fail.
  Viewer(const mjModel* m, const ViewerOptions& options = {});
  ~Viewer();
  Viewer(const Viewer&) = delete;
  Viewer& operator=(const Viewer&) = delete;

  // One control tick: draws d with ghosts at ref_bodies (3 × n, world) and the overlay, handles
  // the keys and sleeps until the tick's wall-clock time (4× longer in slow motion). While paused
  // it keeps drawing and returns after a → step or when unpaused. Throws ViewerClosed.
  void frame(const mjModel* m, mjData* d, const Eigen::Ref<const Eigen::Matrix3Xd>& ref_bodies,
             const ViewerStatus& status);
  // After the run: shows the last frame with status.result until the user quits (returns then).
  void hold(const ViewerStatus& status);
  // Draws the last frame once more and writes it as a binary PPM (P6). Throws hdc::Error(IO).
  void write_screenshot(const ViewerStatus& status, const std::string& path);

 private:
  void draw(const ViewerStatus& status);  // renders scn_ with the overlay and swaps
  void render(const ViewerStatus& status);  // renders scn_ with the overlay into the back buffer
  void poll();                              // events; throws ViewerClosed

  struct Keys {
    bool paused = false, slow = false, quit = false;
    int steps = 0;  // → presses not yet run
  };
  static void on_key(GLFWwindow* w, int key, int scancode, int action, int mods);

  ViewerOptions opt_;
  GLFWwindow* window_ = nullptr;
  Keys keys_;
  mjvScene scn_;
  mjvCamera cam_;
  mjvOption vopt_;
  mjrContext con_;
  double next_wall_ = -1;  // glfwGetTime() when the next tick is due
  double last_draw_ = -1;  // glfwGetTime() after the last frame drawn
  double time_ = 0;        // sim time of the last frame
};

}  // namespace hdc::sim
