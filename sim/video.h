// video.h — offscreen rendering of a rollout to an H.264 video: MuJoCo's renderer on an
// OSMesa (software OpenGL) context, raw RGB frames piped to ffmpeg. The reference motion is
// drawn as translucent "ghost" spheres at its full-set body positions. The defaults render
// faster than real time on one software-GL core (docs/simulation.md "--video").
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

namespace hdc::sim {

// Adds the reference bodies (3 × n, world) to a scene as translucent green spheres of `radius`
// (category decor), as many as the scene has room for: the ghosts of the video and the viewer.
void add_reference_ghosts(mjvScene& scn, const Eigen::Ref<const Eigen::Matrix3Xd>& ref_bodies, double radius);

struct VideoOptions {
  int width = 960, height = 540;  // must fit the scene's offscreen buffer (<visual><global offwidth>)
  double tick_hz = 50.0;          // how often add_frame is called (the control rate)
  int ticks_per_frame = 2;        // a frame every 2nd call: 25 fps at 50 Hz, half the rendering
  int samples = 0;                // multisampling; software GL pays about 2x the frame time for 4
  int slices = 12;                // facets around spheres and capsules (MuJoCo's default is 28)
  int track_body = -1;            // camera follows this body (−1: body 1, the robot's root)
  double distance = 3.0, azimuth = 140.0, elevation = -15.0;
  double ghost_radius = 0.035;
};

class VideoRecorder {
 public:
  // Creates the GL context and starts ffmpeg writing `path`. Throws hdc::Error (IO when ffmpeg
  // cannot be started or the path is empty, Internal when the OpenGL context fails).
  VideoRecorder(const mjModel* m, const std::string& path, const VideoOptions& options = {});
  ~VideoRecorder();  // closes the stream if close() was not called (errors are swallowed)
  VideoRecorder(const VideoRecorder&) = delete;
  VideoRecorder& operator=(const VideoRecorder&) = delete;

  // Renders the current state of d plus ghost markers at ref_bodies (3 × n, world) and an
  // overlay line, on every ticks_per_frame-th call (the first included; the others return at
  // once). Throws hdc::Error(IO) if ffmpeg stopped accepting frames.
  void add_frame(const mjModel* m, mjData* d, const Eigen::Ref<const Eigen::Matrix3Xd>& ref_bodies,
                 const std::string& overlay = "");
  int frames() const noexcept { return frames_; }  // frames written
  double fps() const noexcept { return opt_.tick_hz / opt_.ticks_per_frame; }
  // Finishes the file; throws hdc::Error(IO) if ffmpeg failed.
  void close();

 private:
  struct Gl;
  Gl* gl_ = nullptr;
  VideoOptions opt_;
  std::string path_;
  std::FILE* pipe_ = nullptr;
  std::vector<unsigned char> rgb_;
  mjvScene scn_;
  mjvCamera cam_;
  mjvOption vopt_;
  mjrContext con_;
  int frames_ = 0;
  long calls_ = 0;
};

}  // namespace hdc::sim
