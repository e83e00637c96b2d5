// hdc/kinematics.h — forward kinematics of a floating-base tree read from the URDF.
//
//   RobotModel  immutable: the spec (hdc/robot.h) + the URDF tree turned into a flat list of
//               frames (links in parent-before-child order, then the spec's extended bodies),
//               with the body sets resolved to frame indices. Share one across threads.
//   Kinematics  per-thread workspace: forward(root pose, q) fills world poses of every frame.
//               Allocation-free after construction.
//
// Conventions: quaternions w,x,y,z; q in the spec's joint order; body sets in docs/design.md order.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "hdc/robot.h"

namespace hdc {

class RobotModel {
 public:
  // Builds the tree from spec.urdf_path (urdfdom) and checks it against the spec: every
  // movable URDF joint is a spec joint and back, the limits agree, the root, IMU, extended-body
  // parents and body-set names exist. Throws hdc::Error (IO, Format) naming the file and item.
  explicit RobotModel(RobotSpec spec);
  // Loads the spec json, then the URDF it names.
  static std::shared_ptr<const RobotModel> load(const std::string& spec_json_path);

  const RobotSpec& spec() const noexcept { return spec_; }
  int num_joints() const noexcept { return spec_.num_joints(); }
  int num_links() const noexcept { return num_links_; }      // URDF links (incl. fixed frames)
  int num_frames() const noexcept { return static_cast<int>(frames_.size()); }  // links + extended
  const std::string& frame_name(int f) const { return frames_[static_cast<std::size_t>(f)].name; }
  int frame_index(const std::string& name) const noexcept;  // -1 if unknown
  int root_frame() const noexcept { return 0; }
  int imu_frame() const noexcept { return imu_frame_; }
  // Frame indices of a body set, in the set's order.
  const std::vector<int>& body_frames(BodySet s) const noexcept {
    return s == BodySet::ThreePoint ? three_point_ : full_;
  }
  int num_bodies(BodySet s) const noexcept { return static_cast<int>(body_frames(s).size()); }
  // For each body of the 3-point set, its position in the full set, or -1 if it is not there.
  const std::vector<int>& three_point_in_full() const noexcept { return three_point_in_full_; }
  double total_mass() const noexcept { return total_mass_; }

  struct Frame {
    std::string name;
    int parent = -1;                                    // -1 only for the root
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // in the parent frame
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();   // joint axis in this frame
    int joint = -1;                                     // spec joint index; -1 = rigid
    double mass = 0;                                    // links only
    Eigen::Vector3d com = Eigen::Vector3d::Zero();     // in this frame
  };
  const Frame& frame(int f) const { return frames_[static_cast<std::size_t>(f)]; }

 private:
  RobotSpec spec_;
  std::vector<Frame> frames_;
  int num_links_ = 0;
  int imu_frame_ = -1;
  std::vector<int> three_point_, full_, three_point_in_full_;
  double total_mass_ = 0;
};

class Kinematics {
 public:
  explicit Kinematics(std::shared_ptr<const RobotModel> model);
  explicit Kinematics(const RobotSpec& spec);  // builds its own model

  const RobotModel& model() const noexcept { return *model_; }
  const std::shared_ptr<const RobotModel>& model_ptr() const noexcept { return model_; }

  // World poses of all frames. q has num_joints() entries. No allocation, no checks beyond
  // debug asserts: callers validate sizes once.
  void forward(const Eigen::Vector3d& root_pos, const Eigen::Quaterniond& root_quat,
               const Eigen::Ref<const Eigen::VectorXd>& q) noexcept;

  const Eigen::Vector3d& position(int frame) const { return pos_[static_cast<std::size_t>(frame)]; }
  const Eigen::Matrix3d& rotation(int frame) const { return rot_[static_cast<std::size_t>(frame)]; }
  // Positions of a body set after forward(): out is 3 x num_bodies(s).
  void body_positions(BodySet s, Eigen::Ref<Eigen::Matrix3Xd> out) const noexcept;
  // Same, packed xyz xyz ... (3 * num_bodies(s) doubles).
  void body_positions(BodySet s, double* out_xyz) const noexcept;
  // Whole-body centre of mass (links only) after forward().
  Eigen::Vector3d center_of_mass() const noexcept;

  // Root pose from one measured frame position (e.g. the head from LiDAR SLAM) plus one
  // measured frame orientation (e.g. the IMU's) and q — the paper's real-world setup. Uses the
  // workspace (overwrites the last forward()); no allocation.
  void root_pose_from(int position_frame, const Eigen::Vector3d& position_world, int orientation_frame,
                      const Eigen::Quaterniond& orientation_world, const Eigen::Ref<const Eigen::VectorXd>& q,
                      Eigen::Vector3d& root_pos, Eigen::Quaterniond& root_quat) noexcept;

 private:
  std::shared_ptr<const RobotModel> model_;
  std::vector<Eigen::Vector3d> pos_;
  std::vector<Eigen::Matrix3d> rot_;
};

}  // namespace hdc
