#include "video.h"

#include <GL/osmesa.h>

#include <sys/wait.h>

#include <algorithm>

#include "hdc/error.h"

namespace hdc::sim {

void add_reference_ghosts(mjvScene& scn, const Eigen::Ref<const Eigen::Matrix3Xd>& ref_bodies, double radius) {
  const float ghost[4] = {0.1f, 0.9f, 0.3f, 0.45f};
  const mjtNum size[3] = {radius, 0, 0};
  for (Eigen::Index j = 0; j < ref_bodies.cols() && scn.ngeom < scn.maxgeom; ++j) {
    const mjtNum pos[3] = {ref_bodies(0, j), ref_bodies(1, j), ref_bodies(2, j)};
    mjvGeom* g = &scn.geoms[scn.ngeom++];
    mjv_initGeom(g, mjGEOM_SPHERE, size, pos, nullptr, ghost);
    g->category = mjCAT_DECOR;
  }
}

struct VideoRecorder::Gl {
  OSMesaContext ctx = nullptr;
  std::vector<unsigned char> buffer;  // OSMesa's colour buffer (the window-less "window")
};

namespace {
std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
}  // namespace

VideoRecorder::VideoRecorder(const mjModel* m, const std::string& path, const VideoOptions& options)
    : opt_(options), path_(path) {
  if (path.empty()) throw Error(Status::IO, "video: empty output path");
  if (opt_.width <= 0 || opt_.height <= 0 || opt_.width % 2 || opt_.height % 2 || !(opt_.tick_hz > 0) ||
      opt_.ticks_per_frame < 1 || opt_.samples < 0 || opt_.slices < 3)
    throw Error(Status::InvalidArgument,
                "video: width and height must be positive and even, tick_hz positive, ticks_per_frame >= 1, "
                "samples >= 0, slices >= 3");
  if (opt_.width > m->vis.global.offwidth || opt_.height > m->vis.global.offheight)
    throw Error(Status::InvalidArgument, "video: " + std::to_string(opt_.width) + "x" + std::to_string(opt_.height) +
                                             " exceeds the scene's offscreen buffer " + std::to_string(m->vis.global.offwidth) +
                                             "x" + std::to_string(m->vis.global.offheight));
  gl_ = new Gl;
  gl_->ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 8, nullptr);
  gl_->buffer.resize(static_cast<size_t>(opt_.width) * opt_.height * 4);
  if (!gl_->ctx || !OSMesaMakeCurrent(gl_->ctx, gl_->buffer.data(), GL_UNSIGNED_BYTE, opt_.width, opt_.height)) {
    if (gl_->ctx) OSMesaDestroyContext(gl_->ctx);
    delete gl_;
    throw Error(Status::Internal, "video: cannot create an OSMesa OpenGL context");
  }
  mjv_defaultScene(&scn_);
  mjv_defaultCamera(&cam_);
  mjv_defaultOption(&vopt_);
  mjr_defaultContext(&con_);
  mjv_makeScene(m, &scn_, 2000);
  // Software GL: shadows and reflections cost most of the frame time and add little here.
  scn_.flags[mjRND_SHADOW] = 0;
  scn_.flags[mjRND_REFLECTION] = 0;
  {
    // The context takes multisampling and the shapes' facets from the model: a copy with the
    // video's settings, so the simulation's model stays as it is.
    mjModel* vis = mj_copyModel(nullptr, m);
    if (!vis) {
      mjv_freeScene(&scn_);
      OSMesaDestroyContext(gl_->ctx);
      delete gl_;
      throw Error(Status::Internal, "video: cannot copy the model for rendering");
    }
    vis->vis.quality.offsamples = opt_.samples;
    vis->vis.quality.numslices = opt_.slices;
    vis->vis.quality.numstacks = std::max(2, opt_.slices / 2);
    mjr_makeContext(vis, &con_, mjFONTSCALE_150);
    mj_deleteModel(vis);
  }
  mjr_setBuffer(mjFB_OFFSCREEN, &con_);
  cam_.type = mjCAMERA_TRACKING;
  cam_.trackbodyid = opt_.track_body >= 0 ? opt_.track_body : (m->nbody > 1 ? 1 : 0);
  cam_.distance = opt_.distance;
  cam_.azimuth = opt_.azimuth;
  cam_.elevation = opt_.elevation;
  rgb_.resize(static_cast<size_t>(opt_.width) * opt_.height * 3);

  const std::string cmd = "ffmpeg -y -loglevel error -f rawvideo -pixel_format rgb24 -video_size " +
                          std::to_string(opt_.width) + "x" + std::to_string(opt_.height) + " -framerate " +
                          std::to_string(fps()) +
                          " -i - -vf vflip -c:v libx264 -preset veryfast -pix_fmt yuv420p -crf 23 " + shell_quote(path);
  pipe_ = popen(cmd.c_str(), "w");
  if (!pipe_) {
    mjr_freeContext(&con_);
    mjv_freeScene(&scn_);
    OSMesaDestroyContext(gl_->ctx);
    delete gl_;
    throw Error(Status::IO, "video: cannot start ffmpeg for '" + path + "'");
  }
}

VideoRecorder::~VideoRecorder() {
  try {
    close();
  } catch (...) {
  }
  mjr_freeContext(&con_);
  mjv_freeScene(&scn_);
  if (gl_) {
    OSMesaDestroyContext(gl_->ctx);
    delete gl_;
  }
}

void VideoRecorder::add_frame(const mjModel* m, mjData* d, const Eigen::Ref<const Eigen::Matrix3Xd>& ref_bodies,
                              const std::string& overlay) {
  if (!pipe_) throw Error(Status::State, "video: add_frame after close");
  if (calls_++ % opt_.ticks_per_frame != 0) return;
  mjv_updateScene(m, d, &vopt_, nullptr, &cam_, mjCAT_ALL, &scn_);
  add_reference_ghosts(scn_, ref_bodies, opt_.ghost_radius);
  const mjrRect viewport = {0, 0, opt_.width, opt_.height};
  mjr_render(viewport, &scn_, &con_);
  if (!overlay.empty()) mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, overlay.c_str(), nullptr, &con_);
  mjr_readPixels(rgb_.data(), nullptr, viewport, &con_);
  if (std::fwrite(rgb_.data(), 1, rgb_.size(), pipe_) != rgb_.size())
    throw Error(Status::IO, "video: ffmpeg stopped accepting frames for '" + path_ + "'");
  ++frames_;
}

void VideoRecorder::close() {
  if (!pipe_) return;
  const int rc = pclose(pipe_);
  pipe_ = nullptr;
  if (rc == -1 || !WIFEXITED(rc) || WEXITSTATUS(rc) != 0)
    throw Error(Status::IO, "video: ffmpeg failed writing '" + path_ + "'");
}

}  // namespace hdc::sim
