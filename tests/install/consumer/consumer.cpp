// Out-of-tree C++ consumer of the installed hdc::hdc (headers + static loaders). Exit 0 = good.
#include <cmath>
#include <cstdio>
#include <string>

#include <hdc/controller.h>  // with model.h, dit.h, types.h: the installed headers alone, no src/
#include <hdc/error.h>
#include <hdc/kinematics.h>
#include <hdc/robot.h>
#include <hdc/safety.h>
#include <hdc/schedule.h>
#include <hdc/version.h>

int main() {
  try {
    hdc::ScheduleConfig sc;
    sc.num_levels = 16;
    const hdc::NoiseSchedule schedule(sc);
    if (schedule.alpha_bar(0) != 1.0) throw hdc::Error(hdc::Status::Internal, "alpha_bar(0) != 1");

    // The JSON and URDF loaders are compiled into libhdc_core.a (nlohmann_json, urdfdom).
    const auto model = hdc::RobotModel::load(std::string(HDC_ROBOTS_DIR) + "/h1/h1.json");
    hdc::Kinematics kin(model);
    kin.forward(model->spec().home_root_pos, model->spec().home_root_quat, model->spec().home_q());
    const double head_z = kin.position(model->frame_index("head")).z();
    if (std::abs(head_z - (0.98 + 0.75)) > 1e-9) throw hdc::Error(hdc::Status::Internal, "head height wrong");

    hdc::SafetyMonitor safety(hdc::safety_limits(model->spec()));
    if (!safety.latched()) throw hdc::Error(hdc::Status::Internal, "a new safety monitor must be latched");

    bool rejected = false;
    try {
      hdc::RobotModel::load("/nonexistent/robot.json");
    } catch (const hdc::Error& e) {
      rejected = e.status() == hdc::Status::IO;
    }
    if (!rejected) throw hdc::Error(hdc::Status::Internal, "a missing spec file was not an IO error");

    // The DiT is opaque here (its layout is private to the library); its API links.
    const hdc::Kernel kernel = hdc::resolve_kernel(hdc::Kernel::Auto);
    if (!hdc::kernel_supported(kernel)) throw hdc::Error(hdc::Status::Internal, "resolved kernel unsupported");
    if (std::string(hdc::prediction_name(hdc::Prediction::Epsilon)) != "epsilon")
      throw hdc::Error(hdc::Status::Internal, "prediction_name");

    std::printf("consumer_cpp: hdc %s, %d joints, head z %.3f, kernel %s\n", hdc::version(), model->num_joints(), head_z,
                hdc::kernel_name(kernel));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer_cpp: %s\n", e.what());
    return 1;
  }
}
