// The MuJoCo model of the cell: loading, named ids and inverse kinematics.
#ifndef HRC_TWIN_CELL_MODEL_H_
#define HRC_TWIN_CELL_MODEL_H_

#include <mujoco/mujoco.h>

#include <array>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/twin/cell.h"
#include "hrc/twin/layout.h"

namespace hrc {

// Thrown when the MJCF cannot be loaded or lacks a body, joint, site or geom the twin needs.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Thrown in place of MuJoCo's fatal errors (mju_error), which would otherwise end the process.
class MujocoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

constexpr int kRobotDof = 7;  // rail + 6 arm joints
// the physics step a cell's MJCF may set (option timestep, seconds)
constexpr double kMinTimestep = 0.0005;
constexpr double kMaxTimestep = 0.01;
using JointVector = std::array<double, kRobotDof>;
// the largest MJCF a cell may be, checked before MuJoCo parses it (the default cell: 16 KB and
// about 300 elements): bytes of the file and of each file it includes, and elements of them all
constexpr size_t kMaxMjcfBytes = size_t(4) << 20;
constexpr int kMaxMjcfElements = 20000;

// Returns the embedded default cell MJCF (mjcf/cell.xml at build time).
const char* DefaultCellXml();

// Installs MuJoCo error and warning handlers that never wait on stdin or exit: errors throw
// MujocoError with MuJoCo's message; warnings print one line on stderr and are counted (see
// MujocoWarningCount). Called by CellModel::Load; safe to call repeatedly.
void InstallMujocoHandlers();

// Returns the number of MuJoCo warnings seen by the installed handler in this process.
int MujocoWarningCount();

// The MuJoCo ids of one display row of the cell description (DisplayDef).
struct DisplayIds {
  std::vector<int> geoms;      // kCount: PREFIX0, PREFIX1, ...; kShown: the geom
  std::vector<int> colour_of;  // kCount: the geoms whose colour the shown ones take
  int mocap = -1;              // kBody: the mocap body
};

// The loaded cell: its description, an immutable mjModel plus the ids and the layout the twin
// uses. Shared by all twins (and threads); nothing writes into it after Load.
class CellModel {
 public:
  // Loads `mjcf_path`, or the embedded palletizing MJCF if empty, for cell `description` (the
  // palletizing cell if null), and reads the layout from the sites its stations and zones name.
  // Throws ModelError with the file name and MuJoCo's message, or the first missing name the
  // twin needs; CellError (the description's file:line) for a station, zone or display row
  // whose site, geom or body the MJCF lacks.
  static std::shared_ptr<const CellModel> Load(const std::string& mjcf_path,
                                               std::shared_ptr<const Cell> description = nullptr);

  // Loads the cell of `env.cell` (CellError for a bad description) with `env.mjcf` if set, else
  // the description's MJCF.
  static std::shared_ptr<const CellModel> ForConfig(const EnvConfig& env);

  ~CellModel();
  CellModel(const CellModel&) = delete;
  CellModel& operator=(const CellModel&) = delete;

  const mjModel* model() const { return model_; }
  const std::string& source() const { return source_; }
  const CellLayout& layout() const { return layout_; }
  const Cell& cell() const { return *cell_; }
  const std::shared_ptr<const Cell>& cell_ptr() const { return cell_; }

  // Solves position + "tool pointing down" inverse kinematics for the TCP at world `target`
  // with the rail at `rail_x`, starting from the arm angles of `seed`. Returns the residual
  // error (m + rad); `q` receives the solution.
  double SolveIk(const double target[3], double rail_x, const JointVector& seed,
                 JointVector* q) const;

  // Computes the frames of the robot's bodies (the subtree of body 'carriage'), their geoms and
  // sites in `d` from d->qpos, with the same operations as mj_kinematics (bit-identical
  // results) but skipping the rest of the cell, which never moves with the robot. Reads the
  // world body's frame from `d` (set by any mj_forward or mj_kinematics, e.g. at reset).
  void RobotKinematics(mjData* d) const;

  // Returns a copy of the model in which the flange carries `mass` kg as the payload geom
  // geom_payload[`slot`] (0 piece, 1 box, 2 crate): a solid of that geom's shape added to the
  // flange body's mass, centre of mass and inertia, with the model's constants recomputed
  // (mj_setConst). The copy has the model's sizes, so any mjData of the model steps with it. The
  // caller owns it (mj_deleteModel).
  mjModel* CopyWithPayload(int slot, double mass) const;

  // Computes the TCP position for joint vector `q` into `tcp`.
  void Tcp(const JointVector& q, double tcp[3]) const;

  // ids
  int qpos_adr[kRobotDof];  // qpos address of rail, shoulder_pan, ..., wrist_3
  int dof_adr[kRobotDof];
  int actuator[kRobotDof];
  int tcp_site;
  std::vector<int> robot_geoms;  // links always counted in the SSM distance
  std::vector<int> robot_bodies, robot_body_geoms, robot_body_sites;  // the carriage's subtree
  std::vector<int> geom_tool;        // per tool of the cell: its geom on the flange
  std::vector<int> mocap_rack_tool;  // per tool: its mocap body on the rack (-1: none)
  int geom_payload[3];               // payload_piece, payload_box, payload_crate
  int mocap_human;
  std::vector<DisplayIds> display;  // per display row of the cell description

 private:
  CellModel() = default;
  mjModel* model_ = nullptr;
  std::string source_;
  std::shared_ptr<const Cell> cell_;
  CellLayout layout_;
  uint64_t uid_ = 0;  // unique per loaded model (keys per-thread IK scratch data)
};

}  // namespace hrc

#endif  // HRC_TWIN_CELL_MODEL_H_
