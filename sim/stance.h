// stance.h — whole-body kinematics of a humanoid standing on both feet, on a MuJoCo model.
//
// The solver both the motion generator (motion_gen.h) and the oracle's reference conditioner
// (reference_conditioner.h) use to make a pose standable:
//   - solve_legs(): weighted least squares on (pelvis pose, leg joints) that puts both foot
//     bodies at their targets (hard, weight 1e4) and the pelvis near a wanted pose (soft), legs
//     projected onto their limits, warm-started from the current pose;
//   - the whole-body CoM (MuJoCo subtree of the root), the support polygon of the soles and the
//     cart-table ZMP of a CoM trajectory, for the balance checks.
// It owns a private copy of the model and one mjData: one per thread.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <mujoco/mujoco.h>

#include "hdc/robot.h"

namespace hdc::sim {

// Support polygon (convex, counter-clockwise, world xy) and the signed distance of a point
// inside it (positive inside).
struct SupportPolygon {
  std::vector<Eigen::Vector2d> vertices;
  double inside_distance(const Eigen::Vector2d& p, Eigen::Vector2d* outward_normal = nullptr) const;
};

// The rotation taking `target` to `cur` as a rotation vector (angle in (−π, π]).
Eigen::Vector3d rot_error(const Eigen::Quaterniond& cur, const Eigen::Quaterniond& target);
// Convex hull (counter-clockwise) of points in the plane.
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> p);
// Replaces each value by the signed value of largest magnitude within ±w frames, then smooths
// with a Gaussian of `sigma` frames: a correction covers its frame and ramps in and out.
std::vector<double> spread(const std::vector<double>& v, int w, double sigma);
// The cart-table ZMP (xy) of CoM frame k from its neighbours at `fps`; ground at `ground_z`.
Eigen::Vector2d cart_table_zmp(const Eigen::Vector3d& com_prev, const Eigen::Vector3d& com,
                               const Eigen::Vector3d& com_next, double fps, double ground_z);

struct StanceSolver {
  // Maps the spec's joints, root and feet (spec "feet") onto `model` (copied); throws
  // hdc::Error naming `source` (the scene) for a missing joint/body, InvalidArgument for a spec
  // without feet. The foot targets start at the home pose's feet, the polygon is home's.
  StanceSolver(const RobotSpec& spec, const mjModel* model, const std::string& source);
  // Loads the scene (MJCF) first.
  StanceSolver(const RobotSpec& spec, const std::string& scene_xml);
  ~StanceSolver();
  StanceSolver(const StanceSolver&) = delete;
  StanceSolver& operator=(const StanceSolver&) = delete;

  void set_pose(const Eigen::Vector3d& pos, const Eigen::Quaterniond& quat, const Eigen::VectorXd& q);
  void get_pose(Eigen::Vector3d& pos, Eigen::Quaterniond& quat, Eigen::VectorXd& q) const;
  void forward();  // kinematics + CoM of the current pose
  Eigen::Vector3d body_pos(int b) const { return Eigen::Vector3d(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]); }
  Eigen::Quaterniond body_quat(int b) const {
    return Eigen::Quaterniond(d->xquat[4 * b], d->xquat[4 * b + 1], d->xquat[4 * b + 2], d->xquat[4 * b + 3]);
  }
  Eigen::Vector3d com() const {
    return Eigen::Vector3d(d->subtree_com[3 * root_body], d->subtree_com[3 * root_body + 1],
                           d->subtree_com[3 * root_body + 2]);
  }
  // Feet at foot_pos / foot_quat, pelvis near (want_pos, want_quat); returns the worst foot
  // position error [m] and, in rot_err, the worst orientation error [rad].
  double solve_legs(const Eigen::Vector3d& want_pos, const Eigen::Quaterniond& want_quat, double* rot_err);
  // The support polygon of the soles at the current pose (after forward()): the convex hull of
  // the foot geoms' points within 1 cm of the lowest one; sets ground_z to that lowest height.
  // Throws hdc::Error(Format) when the feet have no sphere/capsule/box geoms or it is degenerate.
  SupportPolygon soles_polygon();

  std::string source;
  mjModel* m = nullptr;
  mjData* d = nullptr;
  int nj = 0;
  std::vector<int> qadr, dadr;   // per spec joint
  int root_body = -1, root_qadr = -1, root_dadr = -1;
  std::vector<int> foot_body;    // left, right
  std::vector<int> leg_joints;   // spec indices of joints between the root and a foot
  std::vector<char> is_leg;      // per spec joint
  std::vector<int> cols;         // solver columns in qvel: root 6 + leg dofs
  std::vector<Eigen::Vector3d> foot_pos;      // targets of solve_legs
  std::vector<Eigen::Quaterniond> foot_quat;
  Eigen::VectorXd lower, upper, vel_limit, home_q;
  Eigen::Vector3d home_pos;
  Eigen::Quaterniond home_quat;
  SupportPolygon home_polygon;
  double ground_z = 0;

 private:
  void init(const RobotSpec& spec);
  std::vector<mjtNum> jacp_, jacr_, dq_;
  Eigen::MatrixXd J_;
  Eigen::VectorXd r_;
};

}  // namespace hdc::sim
