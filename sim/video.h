// video.h — offscreen rendering of a rollout to an H.264 video: MuJoCo's renderer on an
// OSMesa (software OpenGL) context, raw RGB frames piped to ffmpeg. The reference motion is
// drawn as translucent "ghost" spheres at its full-set body positions.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

namespace hdc::sim {

struct VideoOptions {
  int width = 960, height = 540;  // must fit the scene's offscreen buffer (<visual><global offwidth>)
  double fps = 50.0;              // one frame per control tick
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
  // overlay line. Throws hdc::Error(IO) if ffmpeg stopped accepting frames.
  void add_frame(const mjModel* m, mjData* d, const Eigen::Ref<const Eigen::Matrix3Xd>& ref_bodies,
                 const std::string& overlay = "");
  int frames() const noexcept { return frames_; }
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
};

}  // namespace hdc::sim
