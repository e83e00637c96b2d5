// stance.cpp — see stance.h.
#include "stance.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "hdc/error.h"
#include "hdc/input_file.h"

namespace hdc::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

Eigen::Vector3d rot_error(const Eigen::Quaterniond& cur, const Eigen::Quaterniond& target) {
  Eigen::AngleAxisd aa(cur * target.conjugate());
  double a = aa.angle();
  if (a > kPi) a -= 2.0 * kPi;
  return aa.axis() * a;
}

std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (p.size() < 3) return p;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

std::vector<double> spread(const std::vector<double>& v, int w, double sigma) {
  const int n = static_cast<int>(v.size());
  std::vector<double> dil(v.size(), 0.0), out(v.size(), 0.0);
  for (int i = 0; i < n; ++i) {
    double best = 0;
    for (int j = std::max(0, i - w); j <= std::min(n - 1, i + w); ++j)
      if (std::abs(v[static_cast<std::size_t>(j)]) > std::abs(best)) best = v[static_cast<std::size_t>(j)];
    dil[static_cast<std::size_t>(i)] = best;
  }
  const int k = static_cast<int>(std::ceil(3 * sigma));
  for (int i = 0; i < n; ++i) {
    double acc = 0, wsum = 0;
    for (int j = -k; j <= k; ++j) {
      const double g = std::exp(-0.5 * j * j / (sigma * sigma));
      const int idx = std::min(n - 1, std::max(0, i + j));
      acc += g * dil[static_cast<std::size_t>(idx)];
      wsum += g;
    }
    out[static_cast<std::size_t>(i)] = acc / wsum;
  }
  return out;
}

Eigen::Vector2d cart_table_zmp(const Eigen::Vector3d& com_prev, const Eigen::Vector3d& com,
                               const Eigen::Vector3d& com_next, double fps, double ground_z) {
  const Eigen::Vector3d acc = (com_next - 2.0 * com + com_prev) * fps * fps;
  return com.head<2>() - (com.z() - ground_z) / 9.81 * acc.head<2>();
}

double SupportPolygon::inside_distance(const Eigen::Vector2d& p, Eigen::Vector2d* outward_normal) const {
  double worst = -std::numeric_limits<double>::infinity();
  Eigen::Vector2d best_n = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const Eigen::Vector2d& a = vertices[i];
    const Eigen::Vector2d& b = vertices[(i + 1) % vertices.size()];
    const Eigen::Vector2d e = b - a;
    const Eigen::Vector2d n = Eigen::Vector2d(e.y(), -e.x()).normalized();  // outward for CCW
    const double s = n.dot(p - a);
    if (s > worst) {
      worst = s;
      best_n = n;
    }
  }
  if (outward_normal) *outward_normal = best_n;
  return -worst;
}

StanceSolver::StanceSolver(const RobotSpec& spec, const mjModel* model, const std::string& src) : source(src) {
  m = mj_copyModel(nullptr, model);
  if (!m) throw Error(Status::Internal, "cannot copy the MuJoCo model of '" + source + "'");
  init(spec);
}

StanceSolver::StanceSolver(const RobotSpec& spec, const std::string& scene_xml) : source(scene_xml) {
  char err[1000] = "";
  (void)check_input_file(scene_xml, "MuJoCo scene", kMaxSceneFileBytes);  // never a FIFO or /dev/zero to MuJoCo
  m = mj_loadXML(scene_xml.c_str(), nullptr, err, sizeof err);
  if (!m) throw Error(Status::IO, "cannot load MuJoCo scene '" + scene_xml + "': " + err);
  init(spec);
}

StanceSolver::~StanceSolver() {
  if (d) mj_deleteData(d);
  if (m) mj_deleteModel(m);
}

void StanceSolver::init(const RobotSpec& spec) {
  if (!spec.has_feet)
    throw Error(Status::InvalidArgument, "robot spec '" + spec.source +
                                             "' has no \"feet\" section (feet.left, feet.right): the stance solver plants the feet");
  d = mj_makeData(m);
  nj = spec.num_joints();
  const auto n = static_cast<std::size_t>(nj);
  qadr.resize(n);
  dadr.resize(n);
  lower.resize(nj);
  upper.resize(nj);
  vel_limit.resize(nj);
  home_q = spec.home_q();
  for (int j = 0; j < nj; ++j) {
    const auto& js = spec.joints[static_cast<std::size_t>(j)];
    const int id = mj_name2id(m, mjOBJ_JOINT, js.name.c_str());
    if (id < 0 || m->jnt_type[id] != mjJNT_HINGE)
      throw Error(Status::Format, "scene '" + source + "' has no hinge joint '" + js.name + "' of the robot spec");
    qadr[static_cast<std::size_t>(j)] = m->jnt_qposadr[id];
    dadr[static_cast<std::size_t>(j)] = m->jnt_dofadr[id];
    lower[j] = js.lower;
    upper[j] = js.upper;
    vel_limit[j] = js.velocity;
  }
  root_body = mj_name2id(m, mjOBJ_BODY, spec.root_body.c_str());
  if (root_body < 0 || m->body_jntnum[root_body] < 1 || m->jnt_type[m->body_jntadr[root_body]] != mjJNT_FREE)
    throw Error(Status::Format, "scene '" + source + "': root body '" + spec.root_body + "' has no free joint");
  root_qadr = m->jnt_qposadr[m->body_jntadr[root_body]];
  root_dadr = m->jnt_dofadr[m->body_jntadr[root_body]];
  for (int k = 0; k < 6; ++k) cols.push_back(root_dadr + k);
  for (const std::string& name : {spec.feet.left, spec.feet.right}) {
    const int b = mj_name2id(m, mjOBJ_BODY, name.c_str());
    if (b < 0) throw Error(Status::Format, "scene '" + source + "' has no foot body '" + name + "'");
    foot_body.push_back(b);
    for (int a = b; a != root_body && a > 0; a = m->body_parentid[a]) {
      for (int k = 0; k < m->body_jntnum[a]; ++k) {
        const int jid = m->body_jntadr[a] + k;
        const int sj = spec.joint_index(mj_id2name(m, mjOBJ_JOINT, jid));
        if (sj >= 0) {
          leg_joints.push_back(sj);
          cols.push_back(dadr[static_cast<std::size_t>(sj)]);
        }
      }
    }
  }
  is_leg.assign(n, 0);
  for (int j : leg_joints) is_leg[static_cast<std::size_t>(j)] = 1;
  jacp_.assign(static_cast<std::size_t>(3 * m->nv), 0.0);
  jacr_.assign(static_cast<std::size_t>(3 * m->nv), 0.0);
  dq_.assign(static_cast<std::size_t>(m->nv), 0.0);

  // Home: feet targets and the support polygon.
  home_pos = spec.home_root_pos;
  home_quat = spec.home_root_quat;
  set_pose(home_pos, home_quat, home_q);
  forward();
  for (int b : foot_body) {
    foot_pos.push_back(body_pos(b));
    foot_quat.push_back(body_quat(b));
  }
  home_polygon = soles_polygon();
}

SupportPolygon StanceSolver::soles_polygon() {
  std::vector<std::pair<Eigen::Vector3d, double>> pts;  // point, radius
  for (int b : foot_body) {
    for (int g = 0; g < m->ngeom; ++g) {
      if (m->geom_bodyid[g] != b) continue;
      const Eigen::Vector3d c(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
      Eigen::Matrix3d R;
      for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = d->geom_xmat[9 * g + i];
      const mjtNum* sz = m->geom_size + 3 * g;
      switch (m->geom_type[g]) {
        case mjGEOM_SPHERE: pts.emplace_back(c, sz[0]); break;
        case mjGEOM_CAPSULE:
          pts.emplace_back(c + R.col(2) * sz[1], sz[0]);
          pts.emplace_back(c - R.col(2) * sz[1], sz[0]);
          break;
        case mjGEOM_BOX:
          for (int sx = -1; sx <= 1; sx += 2)
            for (int sy = -1; sy <= 1; sy += 2)
              for (int sz2 = -1; sz2 <= 1; sz2 += 2)
                pts.emplace_back(c + R * Eigen::Vector3d(sx * sz[0], sy * sz[1], sz2 * sz[2]), 0.0);
          break;
        default: break;
      }
    }
  }
  if (pts.empty()) throw Error(Status::Format, "scene '" + source + "': foot bodies have no sphere/capsule/box geoms");
  double zlow = std::numeric_limits<double>::infinity();
  for (const auto& p : pts) zlow = std::min(zlow, p.first.z() - p.second);
  std::vector<Eigen::Vector2d> sole;
  for (const auto& p : pts)
    if (p.first.z() - p.second < zlow + 0.01) sole.emplace_back(p.first.x(), p.first.y());
  SupportPolygon poly;
  poly.vertices = convex_hull(sole);
  if (poly.vertices.size() < 3) throw Error(Status::Format, "scene '" + source + "': degenerate support polygon");
  ground_z = zlow;
  return poly;
}

void StanceSolver::set_pose(const Eigen::Vector3d& pos, const Eigen::Quaterniond& quat, const Eigen::VectorXd& q) {
  for (int k = 0; k < 3; ++k) d->qpos[root_qadr + k] = pos[k];
  d->qpos[root_qadr + 3] = quat.w();
  d->qpos[root_qadr + 4] = quat.x();
  d->qpos[root_qadr + 5] = quat.y();
  d->qpos[root_qadr + 6] = quat.z();
  for (int j = 0; j < nj; ++j) d->qpos[qadr[static_cast<std::size_t>(j)]] = q[j];
}

void StanceSolver::get_pose(Eigen::Vector3d& pos, Eigen::Quaterniond& quat, Eigen::VectorXd& q) const {
  pos = Eigen::Vector3d(d->qpos[root_qadr], d->qpos[root_qadr + 1], d->qpos[root_qadr + 2]);
  quat = Eigen::Quaterniond(d->qpos[root_qadr + 3], d->qpos[root_qadr + 4], d->qpos[root_qadr + 5],
                            d->qpos[root_qadr + 6]).normalized();
  for (int j = 0; j < nj; ++j) q[j] = d->qpos[qadr[static_cast<std::size_t>(j)]];
}

void StanceSolver::forward() {
  mj_kinematics(m, d);
  mj_comPos(m, d);
}

double StanceSolver::solve_legs(const Eigen::Vector3d& want_pos, const Eigen::Quaterniond& want_quat, double* rot_err) {
  const int nv = m->nv, nc = static_cast<int>(cols.size());
  const int nf = static_cast<int>(foot_body.size());
  const int rows = 6 * nf + 6;
  J_.resize(rows, nc);
  r_.resize(rows);
  double foot_err = 0, foot_rot = 0;
  for (int it = 0; it < 40; ++it) {
    forward();
    foot_err = foot_rot = 0;
    auto add_body = [&](int row, int b, const Eigen::Vector3d& tp, const Eigen::Quaterniond& tq, double wp, double wr) {
      mj_jacBody(m, d, jacp_.data(), jacr_.data(), b);
      const Eigen::Vector3d ep = body_pos(b) - tp;
      const Eigen::Vector3d er = rot_error(body_quat(b), tq);
      for (int k = 0; k < 3; ++k) {
        r_[row + k] = wp * ep[k];
        r_[row + 3 + k] = wr * er[k];
        for (int c = 0; c < nc; ++c) {
          J_(row + k, c) = wp * jacp_[static_cast<std::size_t>(k * nv + cols[static_cast<std::size_t>(c)])];
          J_(row + 3 + k, c) = wr * jacr_[static_cast<std::size_t>(k * nv + cols[static_cast<std::size_t>(c)])];
        }
      }
      return std::make_pair(ep.norm(), er.norm());
    };
    for (int f = 0; f < nf; ++f) {
      const auto e = add_body(6 * f, foot_body[static_cast<std::size_t>(f)], foot_pos[static_cast<std::size_t>(f)],
                              foot_quat[static_cast<std::size_t>(f)], 1e4, 1e4);
      foot_err = std::max(foot_err, e.first);
      foot_rot = std::max(foot_rot, e.second);
    }
    add_body(6 * nf, root_body, want_pos, want_quat, 1.0, 0.5);
    Eigen::MatrixXd H = J_.transpose() * J_;
    H.diagonal().array() += 1e-6;
    Eigen::VectorXd step = H.ldlt().solve(-J_.transpose() * r_);
    if (step.norm() > 0.2) step *= 0.2 / step.norm();  // trust region: no wild jumps near singularities
    std::fill(dq_.begin(), dq_.end(), 0.0);
    for (int c = 0; c < nc; ++c) dq_[static_cast<std::size_t>(cols[static_cast<std::size_t>(c)])] = step[c];
    mj_integratePos(m, d->qpos, dq_.data(), 1.0);
    for (int j : leg_joints) {
      mjtNum& v = d->qpos[qadr[static_cast<std::size_t>(j)]];
      v = std::min(upper[j], std::max(lower[j], v));
    }
    if (step.norm() < 1e-10) break;
  }
  forward();
  foot_err = foot_rot = 0;
  for (int f = 0; f < nf; ++f) {
    const int b = foot_body[static_cast<std::size_t>(f)];
    foot_err = std::max(foot_err, (body_pos(b) - foot_pos[static_cast<std::size_t>(f)]).norm());
    foot_rot = std::max(foot_rot, rot_error(body_quat(b), foot_quat[static_cast<std::size_t>(f)]).norm());
  }
  if (rot_err) *rot_err = foot_rot;
  return foot_err;
}

}  // namespace hdc::sim
