// VideoRecorder: the default video (960x540, a frame every 2nd control tick = 25 fps, H.264) as
// ffprobe reads it back, and its refusals.
#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <string>

#include <unistd.h>

#include "hdc/error.h"
#include "sim.h"
#include "sim_fixture.h"
#include "video.h"

using namespace hdc::sim;

namespace {
std::string run(const std::string& cmd) {
  std::string out;
  if (std::FILE* p = popen(cmd.c_str(), "r")) {
    char buf[256];
    while (std::fgets(buf, sizeof buf, p)) out += buf;
    pclose(p);
  }
  return out;
}
}  // namespace

TEST_CASE("video: the default options write 960x540 H.264 at 25 fps, a frame every 2nd tick", "[video]") {
  const auto path = std::filesystem::temp_directory_path() / ("hdc_video_" + std::to_string(::getpid()) + ".mp4");
  Sim sim(hdc_test::sim_model(), SimOptions{});
  const Eigen::Matrix3Xd ghosts = sim.body_positions();
  {
    VideoRecorder video(sim.model(), path.string());
    CHECK(video.fps() == 25.0);
    for (int tick = 0; tick < 9; ++tick) video.add_frame(sim.model(), sim.data(), ghosts, "t");
    CHECK(video.frames() == 5);  // ticks 0, 2, 4, 6, 8
    video.close();
  }
  CHECK(run("ffprobe -v error -select_streams v:0 -count_frames -show_entries "
            "stream=codec_name,width,height,r_frame_rate,nb_read_frames -of csv=p=0 '" + path.string() + "'") ==
        "h264,960,540,25/1,5\n");
  std::filesystem::remove(path);
}

TEST_CASE("video: bad options and a frame after close are refused", "[video]") {
  Sim sim(hdc_test::sim_model(), SimOptions{});
  VideoOptions o;
  o.ticks_per_frame = 0;
  CHECK_THROWS_WITH(VideoRecorder(sim.model(), "/tmp/x.mp4", o), Catch::Contains("ticks_per_frame >= 1"));
  o = {};
  o.width = 4000;
  CHECK_THROWS_WITH(VideoRecorder(sim.model(), "/tmp/x.mp4", o), Catch::Contains("exceeds the scene's offscreen buffer"));
  const auto path = std::filesystem::temp_directory_path() / ("hdc_video_closed_" + std::to_string(::getpid()) + ".mp4");
  VideoRecorder video(sim.model(), path.string());
  video.add_frame(sim.model(), sim.data(), sim.body_positions(), "");
  video.close();
  CHECK_THROWS_AS(video.add_frame(sim.model(), sim.data(), sim.body_positions(), ""), hdc::Error);
  std::filesystem::remove(path);
}
