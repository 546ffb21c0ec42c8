#include "hrc/twin/cell_model.h"

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <vector>

#include "default_cell_xml.h"
#include "hrc/base/file_io.h"

namespace hrc {
namespace {

std::atomic<int> g_warnings{0};

// mju_error must not return: throwing is the only way out that keeps the process alive
void OnMujocoError(const char* msg) { throw MujocoError(std::string("MuJoCo: ") + msg); }

void OnMujocoWarning(const char* msg) {
  ++g_warnings;
  std::fprintf(stderr, "warning: MuJoCo: %s\n", msg);
}

int Id(const mjModel* m, mjtObj type, const char* name, const std::string& source) {
  int id = mj_name2id(m, type, name);
  if (id < 0) {
    throw ModelError(source + ": MJCF lacks the " + mju_type2Str(type) + " '" + name +
                     "' that the twin needs");
  }
  return id;
}

int Mocap(const mjModel* m, const char* name, const std::string& source) {
  int body = Id(m, mjOBJ_BODY, name, source);
  if (m->body_mocapid[body] < 0) throw ModelError(source + ": body '" + name + "' must be mocap");
  return m->body_mocapid[body];
}

// a number as the MJCF would spell it
std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

// the files an MJCF text includes (<include file="..."/>), as written
std::vector<std::string> IncludedFiles(const std::string& xml) {
  std::vector<std::string> files;
  for (size_t at = xml.find("<include"); at != std::string::npos;
       at = xml.find("<include", at + 8)) {
    const size_t end = xml.find('>', at);
    const size_t attr = xml.find("file", at);
    if (end == std::string::npos || attr == std::string::npos || attr > end) continue;
    const size_t open = xml.find_first_of("\"'", attr);
    if (open == std::string::npos || open > end) continue;
    const size_t close = xml.find(xml[open], open + 1);
    if (close == std::string::npos || close > end) continue;
    files.push_back(xml.substr(open + 1, close - open - 1));
  }
  return files;
}

// refuses an MJCF (with the files it includes) over kMaxMjcfBytes per file or kMaxMjcfElements
// in all before MuJoCo parses it: a huge model would take unbounded time to load
void CheckMjcfSize(const std::string& source, const std::string& path, int depth, int* elements) {
  std::string xml;
  try {
    xml = ReadFile(path, "MJCF file", kMaxMjcfBytes);
  } catch (const IoError& e) {
    throw ModelError(depth == 0 ? std::string(e.what())
                                : source + ": includes " + std::string(e.what()));
  }
  for (size_t at = xml.find('<'); at != std::string::npos; at = xml.find('<', at + 1)) {
    const char next = at + 1 < xml.size() ? xml[at + 1] : '/';
    *elements += next != '/' && next != '!' && next != '?';
  }
  if (*elements > kMaxMjcfElements) {
    throw ModelError(source + ": over " + std::to_string(kMaxMjcfElements) +
                     " XML elements (a cell needs a few hundred); not loaded");
  }
  if (depth >= 8) throw ModelError(source + ": includes nested over 8 deep");
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  for (const std::string& file : IncludedFiles(xml)) {
    const std::filesystem::path included(file);
    CheckMjcfSize(source, (included.is_absolute() ? included : dir / included).string(), depth + 1,
                  elements);
  }
}

// world positions of the sites and bodies at the model's reference configuration; every
// coordinate the twin reads must be finite and every work point over the floor
CellLayout ReadLayout(const mjModel* m, const Cell& cell, const std::string& source) {
  CellLayout layout;
  std::unique_ptr<mjData, void (*)(mjData*)> d(mj_makeData(m), mj_deleteData);
  mj_kinematics(m, d.get());
  const int floor = mj_name2id(m, mjOBJ_GEOM, "floor");
  if (floor >= 0 && m->geom_type[floor] == mjGEOM_PLANE) {
    for (int i = 0; i < 2; ++i) {
      const double c = d->geom_xpos[3 * floor + i], half = m->geom_size[3 * floor + i];
      if (!std::isfinite(c) || !std::isfinite(half)) {
        throw ModelError(source + ": geom 'floor' has a position or size that is not finite");
      }
      if (half > 0) {  // a plane of size 0 is infinite in that direction
        layout.floor_min[i] = c - half;
        layout.floor_max[i] = c + half;
      }
    }
  }
  auto site = [&](const char* name) {
    const mjtNum* p = d->site_xpos + 3 * Id(m, mjOBJ_SITE, name, source);
    const std::string at = "site '" + std::string(name) + "' at (" + Num(p[0]) + ", " + Num(p[1]) +
                           ", " + Num(p[2]) + ")";
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      throw ModelError(source + ": " + at + ": its coordinates must be finite numbers");
    }
    for (int i = 0; i < 2; ++i) {
      if (p[i] < layout.floor_min[i] || p[i] > layout.floor_max[i]) {
        throw ModelError(source + ": " + at + ": lies outside the floor (geom 'floor': x in [" +
                         Num(layout.floor_min[0]) + ", " + Num(layout.floor_max[0]) + "], y in [" +
                         Num(layout.floor_min[1]) + ", " + Num(layout.floor_max[1]) + "])");
      }
    }
    return Point3{p[0], p[1], p[2]};
  };
  // every station and zone of the description names a site of this MJCF
  for (const auto* rows : {&cell.stations(), &cell.zones()}) {
    for (const SiteDef& row : *rows) {
      if (mj_name2id(m, mjOBJ_SITE, row.site.c_str()) < 0) {
        throw CellError(cell.At(row.line) + ": " + (rows == &cell.stations() ? "station" : "zone") +
                        " '" + row.name + "': site '" + row.site + "' is not in " + source);
      }
    }
  }
  for (const SiteDef& station : cell.stations()) layout.place.push_back(site(station.site.c_str()));
  for (const SiteDef& zone : cell.zones()) {
    const Point3 q = site(zone.site.c_str());
    layout.zone.push_back({q[0], q[1]});
  }
  layout.robot_home = site(kRobotHomeSite);
  const int rail = Id(m, mjOBJ_JOINT, "rail", source);
  if (!m->jnt_limited[rail] || !std::isfinite(m->jnt_range[2 * rail]) ||
      !std::isfinite(m->jnt_range[2 * rail + 1]) ||
      !(m->jnt_range[2 * rail] < m->jnt_range[2 * rail + 1])) {
    throw ModelError(source + ": joint 'rail' needs a finite range (the carriage's travel)");
  }
  layout.rail_min = m->jnt_range[2 * rail];
  layout.rail_max = m->jnt_range[2 * rail + 1];
  const mjtNum* carriage = d->xpos + 3 * Id(m, mjOBJ_BODY, "carriage", source);
  if (!std::isfinite(carriage[0]) || !std::isfinite(carriage[1]) || !std::isfinite(carriage[2])) {
    throw ModelError(source + ": body 'carriage': its position must be finite numbers");
  }
  layout.rail_y = carriage[1];
  const int human = Id(m, mjOBJ_GEOM, "human", source);
  if (m->geom_type[human] != mjGEOM_BOX) {
    throw ModelError(source + ": geom 'human' must be a box (the human volume)");
  }
  for (int i = 0; i < 3; ++i) {
    layout.human_half[i] = m->geom_size[3 * human + i];
    if (!std::isfinite(layout.human_half[i]) || layout.human_half[i] <= 0) {
      throw ModelError(source + ": geom 'human': its size must be positive finite numbers");
    }
  }
  return layout;
}

}  // namespace

const char* DefaultCellXml() { return kDefaultCellXml; }

void InstallMujocoHandlers() {
  // once per process: models may be loaded on several threads at once
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = OnMujocoError;
    mju_user_warning = OnMujocoWarning;
  });
}

int MujocoWarningCount() { return g_warnings.load(); }

std::shared_ptr<const CellModel> CellModel::ForConfig(const EnvConfig& env) {
  std::shared_ptr<const Cell> description = Cell::Load(env.cell);
  return Load(env.mjcf.empty() ? description->mjcf() : env.mjcf, description);
}

std::shared_ptr<const CellModel> CellModel::Load(const std::string& mjcf_path,
                                                 std::shared_ptr<const Cell> description) {
  InstallMujocoHandlers();
  static std::atomic<uint64_t> next_uid{1};
  std::shared_ptr<CellModel> cell(new CellModel);
  cell->uid_ = next_uid++;
  cell->cell_ = description ? std::move(description) : DefaultCell();
  char error[1024] = "";
  try {
    if (mjcf_path.empty()) {
      cell->source_ = "embedded cell.xml";
      mjVFS vfs;
      mj_defaultVFS(&vfs);
      const char* xml = DefaultCellXml();
      int size = static_cast<int>(std::strlen(xml));
      mj_makeEmptyFileVFS(&vfs, "cell.xml", size);
      std::memcpy(vfs.filedata[0], xml, size);
      cell->model_ = mj_loadXML("cell.xml", &vfs, error, sizeof(error));
      mj_deleteVFS(&vfs);
    } else {
      cell->source_ = mjcf_path;
      int elements = 0;
      CheckMjcfSize(mjcf_path, mjcf_path, 0, &elements);
      cell->model_ = mj_loadXML(mjcf_path.c_str(), nullptr, error, sizeof(error));
    }
  } catch (const MujocoError& e) {
    throw ModelError(cell->source_ + ": " + e.what());
  }
  if (!cell->model_) {
    // one line: MuJoCo's parser messages span several
    std::string message = error;
    for (char& ch : message) ch = (ch == '\n' || ch == '\r') ? ' ' : ch;
    throw ModelError(cell->source_ + ": malformed MJCF: " + message);
  }

  const mjModel* m = cell->model_;
  const std::string& src = cell->source_;
  // the physics options the twin depends on
  const double dt = m->opt.timestep;
  if (!std::isfinite(dt) || dt < kMinTimestep || dt > kMaxTimestep) {
    throw ModelError(src + ": option timestep=" + Num(dt) + " is outside [" + Num(kMinTimestep) +
                     ", " + Num(kMaxTimestep) + "] s (the twin's physics step)");
  }
  if (m->opt.integrator != mjINT_EULER && m->opt.integrator != mjINT_IMPLICIT) {
    throw ModelError(src +
                     ": option integrator must be Euler or implicit (the integrators the "
                     "dynamic mode is verified with), got " +
                     (m->opt.integrator == mjINT_RK4 ? "RK4" : "another"));
  }
  static const char* joints[kRobotDof] = {"rail",    "shoulder_pan", "shoulder_lift", "elbow",
                                          "wrist_1", "wrist_2",      "wrist_3"};
  for (int i = 0; i < kRobotDof; ++i) {
    int j = Id(m, mjOBJ_JOINT, joints[i], src);
    cell->qpos_adr[i] = m->jnt_qposadr[j];
    cell->dof_adr[i] = m->jnt_dofadr[j];
    int a = Id(m, mjOBJ_ACTUATOR, joints[i], src);
    if (m->actuator_trnid[2 * a] != j) {
      throw ModelError(src + ": actuator '" + joints[i] + "' must drive joint '" + joints[i] + "'");
    }
    cell->actuator[i] = a;
  }
  cell->tcp_site = Id(m, mjOBJ_SITE, "tcp", src);
  // the robot's subtree, parents before children (MuJoCo numbers bodies that way)
  const int carriage = Id(m, mjOBJ_BODY, "carriage", src);
  std::vector<bool> in_robot(m->nbody, false);
  for (int b = carriage; b < m->nbody; ++b) {
    in_robot[b] = b == carriage || in_robot[m->body_parentid[b]];
    if (in_robot[b]) cell->robot_bodies.push_back(b);
  }
  for (int g = 0; g < m->ngeom; ++g) {
    if (in_robot[m->geom_bodyid[g]]) cell->robot_body_geoms.push_back(g);
  }
  for (int i = 0; i < m->nsite; ++i) {
    if (in_robot[m->site_bodyid[i]]) cell->robot_body_sites.push_back(i);
  }
  for (int b : cell->robot_bodies) {
    for (int j = m->body_jntadr[b]; j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      if (m->jnt_type[j] != mjJNT_SLIDE && m->jnt_type[j] != mjJNT_HINGE) {
        throw ModelError(src + ": the robot may only have slide and hinge joints");
      }
    }
  }
  for (const char* g :
       {"carriage", "base", "shoulder", "upper_arm", "forearm", "wrist_1", "wrist_2", "wrist_3"}) {
    cell->robot_geoms.push_back(Id(m, mjOBJ_GEOM, g, src));
  }
  const Cell& desc = *cell->cell_;
  const std::string named = src + " (cell '" + desc.name() + "', " + desc.source() + ")";
  for (const ToolDef& t : desc.tools()) {
    cell->geom_tool.push_back(Id(m, mjOBJ_GEOM, t.geom.c_str(), named));
    cell->mocap_rack_tool.push_back(t.rack.empty() ? -1 : Mocap(m, t.rack.c_str(), named));
  }
  cell->geom_payload[0] = Id(m, mjOBJ_GEOM, "payload_piece", src);
  cell->geom_payload[1] = Id(m, mjOBJ_GEOM, "payload_box", src);
  cell->geom_payload[2] = Id(m, mjOBJ_GEOM, "payload_crate", src);
  cell->mocap_human = Mocap(m, "human", src);
  // what the scene shows of the line: each display row's geoms or mocap body
  for (const DisplayDef& row : desc.display()) {
    DisplayIds ids;
    const std::string at = desc.At(row.line);
    switch (row.kind) {
      case DisplayDef::kCount:
        for (int i = 0;; ++i) {
          const int g = mj_name2id(m, mjOBJ_GEOM, (row.geoms + std::to_string(i)).c_str());
          if (g < 0) break;
          ids.geoms.push_back(g);
        }
        if (ids.geoms.empty()) {
          throw ModelError(at + ": display row '" + row.geoms + "': " + src + " has no geom '" +
                           row.geoms + "0'");
        }
        for (const std::string& c : row.colour_of) {
          ids.colour_of.push_back(Id(m, mjOBJ_GEOM, c.c_str(), at + " (" + src + ")"));
        }
        break;
      case DisplayDef::kShown:
        ids.geoms.push_back(Id(m, mjOBJ_GEOM, row.geoms.c_str(), at + " (" + src + ")"));
        break;
      case DisplayDef::kBody:
        ids.mocap = Mocap(m, row.geoms.c_str(), at + " (" + src + ")");
        break;
    }
    cell->display.push_back(std::move(ids));
  }
  try {
    cell->layout_ = ReadLayout(m, desc, named);
    // one full forward pass at load: MuJoCo's run-time errors (e.g. a stack too small for the
    // model) surface here, named with the file, instead of inside a worker later
    std::unique_ptr<mjData, void (*)(mjData*)> d(mj_makeData(m), mj_deleteData);
    mj_forward(m, d.get());
  } catch (const MujocoError& e) {
    throw ModelError(src + ": " + e.what());
  }
  return cell;
}

CellModel::~CellModel() { mj_deleteModel(model_); }

mjModel* CellModel::CopyWithPayload(int slot, double mass) const {
  using Eigen::Matrix3d;
  using Eigen::Vector3d;
  mjModel* m = mj_copyModel(nullptr, model_);
  const int g = geom_payload[slot];
  const int b = m->geom_bodyid[g];
  const mjtNum* size = m->geom_size + 3 * g;
  // the payload's inertia about its centre, in its own frame: a solid box or cylinder (axis z)
  Vector3d own;
  if (m->geom_type[g] == mjGEOM_BOX) {
    const double x2 = 4 * size[0] * size[0], y2 = 4 * size[1] * size[1], z2 = 4 * size[2] * size[2];
    own = Vector3d(y2 + z2, x2 + z2, x2 + y2) * mass / 12;
  } else {
    const double r2 = size[0] * size[0], h2 = 4 * size[1] * size[1];
    own = Vector3d((3 * r2 + h2) / 12, (3 * r2 + h2) / 12, r2 / 2) * mass;
  }
  auto rotation = [](const mjtNum* quat) {
    mjtNum mat[9];
    mju_quat2Mat(mat, quat);
    return Matrix3d(Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>>(mat));
  };
  const Matrix3d rb = rotation(m->body_iquat + 4 * b), rg = rotation(m->geom_quat + 4 * g);
  const Vector3d cb(m->body_ipos + 3 * b), cg(m->geom_pos + 3 * g);
  const double mb = m->body_mass[b], total = mb + mass;
  const Vector3d c = (mb * cb + mass * cg) / total;
  // both inertias about the common centre (parallel axes), in the body frame
  auto shift = [](double mass, const Vector3d& r) {
    return Matrix3d(mass * (r.squaredNorm() * Matrix3d::Identity() - r * r.transpose()));
  };
  const Matrix3d inertia = rb * Vector3d(m->body_inertia + 3 * b).asDiagonal() * rb.transpose() +
                           shift(mb, cb - c) + rg * own.asDiagonal() * rg.transpose() +
                           shift(mass, cg - c);
  // its principal axes: a right-handed frame
  Eigen::SelfAdjointEigenSolver<Matrix3d> eig(inertia);
  Matrix3d axes = eig.eigenvectors();
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
  const Eigen::Quaterniond q(axes);
  m->body_mass[b] = total;
  for (int i = 0; i < 3; ++i) {
    m->body_ipos[3 * b + i] = c[i];
    m->body_inertia[3 * b + i] = eig.eigenvalues()[i];
  }
  m->body_iquat[4 * b] = q.w();
  m->body_iquat[4 * b + 1] = q.x();
  m->body_iquat[4 * b + 2] = q.y();
  m->body_iquat[4 * b + 3] = q.z();
  mjData* d = mj_makeData(m);
  mj_setConst(m, d);
  mj_deleteData(d);
  return m;
}

void CellModel::RobotKinematics(mjData* d) const {
  const mjModel* m = model_;
  // body frames from the parent's: fixed offset, then the joints in order
  for (int b : robot_bodies) {
    const int parent = m->body_parentid[b];
    mjtNum pos[3], quat[4], vec[3], vec1[3], xaxis[3], xanchor[3], qloc[4];
    mju_rotVecMat(vec, m->body_pos + 3 * b, d->xmat + 9 * parent);
    mju_add3(pos, d->xpos + 3 * parent, vec);
    mju_mulQuat(quat, d->xquat + 4 * parent, m->body_quat + 4 * b);
    for (int j = m->body_jntadr[b]; j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      const int qadr = m->jnt_qposadr[j];
      const mjtNum angle = d->qpos[qadr] - m->qpos0[qadr];
      mju_rotVecQuat(xaxis, m->jnt_axis + 3 * j, quat);
      mju_rotVecQuat(xanchor, m->jnt_pos + 3 * j, quat);
      mju_addTo3(xanchor, pos);
      if (m->jnt_type[j] == mjJNT_SLIDE) {
        mju_addToScl3(pos, xaxis, angle);
      } else {
        // rotate about the axis, keeping the anchor in place
        mju_axisAngle2Quat(qloc, m->jnt_axis + 3 * j, angle);
        mju_mulQuat(quat, quat, qloc);
        mju_sub3(vec, xanchor, pos);
        mju_rotVecQuat(vec1, m->jnt_pos + 3 * j, quat);
        pos[0] += (vec[0] - vec1[0]);
        pos[1] += (vec[1] - vec1[1]);
        pos[2] += (vec[2] - vec1[2]);
      }
      mju_copy3(d->xanchor + 3 * j, xanchor);
      mju_copy3(d->xaxis + 3 * j, xaxis);
    }
    mju_normalize4(quat);
    mju_copy4(d->xquat + 4 * b, quat);
    mju_copy3(d->xpos + 3 * b, pos);
    mju_quat2Mat(d->xmat + 9 * b, quat);
  }
  for (int b : robot_bodies) {
    mj_local2Global(d, d->xipos + 3 * b, d->ximat + 9 * b, m->body_ipos + 3 * b,
                    m->body_iquat + 4 * b, b, m->body_sameframe[b]);
  }
  for (int g : robot_body_geoms) {
    mj_local2Global(d, d->geom_xpos + 3 * g, d->geom_xmat + 9 * g, m->geom_pos + 3 * g,
                    m->geom_quat + 4 * g, m->geom_bodyid[g], m->geom_sameframe[g]);
  }
  for (int i : robot_body_sites) {
    mj_local2Global(d, d->site_xpos + 3 * i, d->site_xmat + 9 * i, m->site_pos + 3 * i,
                    m->site_quat + 4 * i, m->site_bodyid[i], m->site_sameframe[i]);
  }
}

void CellModel::Tcp(const JointVector& q, double tcp[3]) const {
  mjData* d = mj_makeData(model_);
  for (int i = 0; i < kRobotDof; ++i) d->qpos[qpos_adr[i]] = q[i];
  mj_kinematics(model_, d);
  mju_copy3(tcp, d->site_xpos + 3 * tcp_site);
  mj_deleteData(d);
}

double CellModel::SolveIk(const double target[3], double rail_x, const JointVector& seed,
                          JointVector* q) const {
  // one scratch mjData per thread: IK runs thousands of times at load
  thread_local std::unique_ptr<mjData, void (*)(mjData*)> scratch(nullptr, mj_deleteData);
  thread_local uint64_t scratch_owner = 0;
  if (!scratch || scratch_owner != uid_) {
    scratch.reset(mj_makeData(model_));
    scratch_owner = uid_;
  }
  mjData* d = scratch.get();
  const int nv = model_->nv;
  std::vector<mjtNum> jacp(3 * nv), jacr(3 * nv);
  *q = seed;
  (*q)[0] = rail_x;
  double err_norm = 1e9;
  for (int iter = 0; iter < 300; ++iter) {
    for (int i = 0; i < kRobotDof; ++i) d->qpos[qpos_adr[i]] = (*q)[i];
    mj_kinematics(model_, d);
    mj_comPos(model_, d);
    // task error: position, and tool axis (flange +y) aligned with world -z
    const mjtNum* p = d->site_xpos + 3 * tcp_site;
    const mjtNum* r = d->site_xmat + 9 * tcp_site;
    double axis[3] = {r[1], r[4], r[7]};
    double down[3] = {0, 0, -1};
    double e[6];
    for (int i = 0; i < 3; ++i) e[i] = target[i] - p[i];
    mju_cross(e + 3, axis, down);
    err_norm = std::sqrt(mju_dot(e, e, 3)) + std::sqrt(mju_dot(e + 3, e + 3, 3)) +
               (mju_dot(axis, down, 3) < 0 ? 1 : 0);
    if (err_norm < 1e-7) break;
    mj_jacSite(model_, d, jacp.data(), jacr.data(), tcp_site);
    // damped least squares over the 6 arm joints: dq = J^T (J J^T + l I)^-1 e
    double J[6][6];
    for (int k = 0; k < 6; ++k) {
      for (int row = 0; row < 3; ++row) {
        J[row][k] = jacp[row * nv + dof_adr[k + 1]];
        J[row + 3][k] = jacr[row * nv + dof_adr[k + 1]];
      }
    }
    double A[36], rhs[6], y[6];
    for (int a = 0; a < 6; ++a) {
      for (int b = 0; b < 6; ++b) {
        double s = 0;
        for (int k = 0; k < 6; ++k) s += J[a][k] * J[b][k];
        A[6 * a + b] = s + (a == b ? 1e-4 : 0);
      }
      rhs[a] = e[a];
    }
    mju_cholFactor(A, 6, 0);
    mju_cholSolve(y, A, rhs, 6);
    for (int k = 0; k < 6; ++k) {
      double dq = 0;
      for (int a = 0; a < 6; ++a) dq += J[a][k] * y[a];
      (*q)[k + 1] += std::clamp(dq, -0.2, 0.2);
    }
  }
  return err_norm;
}

}  // namespace hrc
