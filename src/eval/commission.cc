#include "hrc/eval/commission.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "hrc/twin/twin.h"

namespace hrc {
namespace {

// how long a stop is followed after its command (s): far beyond any stop of the twin's servos
constexpr double kStopWindow = 3.0;
// a point slower than this at the command (m/s) is left out of the distance-per-speed ratio
constexpr double kRatioMinSpeed = 0.05;
// the human's position while measuring: far from the cell, so the SSM never slows the robot
constexpr Point2 kHumanAway = {40, 40};

// the tool an action of `cell` carries `payload` with (the first such; else the initial tool)
int ToolCarrying(const Cell& cell, Payload payload) {
  for (const ActionDef& a : cell.actions()) {
    for (const VariantDef& v : a.variants) {
      for (const VisitDef& visit : v.visits) {
        if (visit.payload >= 0 && kPayloads[visit.payload] == payload && a.tool >= 0) return a.tool;
      }
    }
  }
  return cell.initial_tool();
}

int AxisIndex(const std::string& axis) {
  for (int i = 0; i < 4; ++i) {
    if (axis == kCommissionAxes[i]) return i;  // rail, shoulder_pan, shoulder_lift, elbow
  }
  throw ConfigError("commission: unknown axis '" + axis +
                    "' (one of: rail, shoulder_pan, shoulder_lift, elbow)");
}

// the arm's pose in `extension` (short: home; long: stretched out horizontally)
JointVector Pose(const Planner& planner, const std::string& extension) {
  JointVector q = planner.Home(0);
  if (extension == "long") {
    q[2] = -M_PI / 2;  // shoulder_lift: the upper arm horizontal
    q[3] = 0;          // elbow: the forearm in line with it
    q[4] = 0;
  }
  return q;
}

// the points of the arm whose travel is measured: both ends of every robot geom, of the mounted
// tool and of the payload, and the TCP
struct TrackedPoints {
  std::vector<std::string> names;
  std::vector<std::array<double, 3>> at;
};

TrackedPoints Track(const Twin& twin, const std::vector<int>& geoms) {
  const mjModel* m = twin.model();
  const mjData* d = twin.data();
  TrackedPoints out;
  for (int g : geoms) {
    const Capsule c = GeomCapsule(m, d, g);
    const char* name = mj_id2name(m, mjOBJ_GEOM, g);
    out.names.push_back(std::string(name ? name : "geom") + " end 0");
    out.at.push_back({c.p0[0], c.p0[1], c.p0[2]});
    out.names.push_back(std::string(name ? name : "geom") + " end 1");
    out.at.push_back({c.p1[0], c.p1[1], c.p1[2]});
  }
  double tcp[3];
  twin.TcpPosition(tcp);
  out.names.push_back("tcp");
  out.at.push_back({tcp[0], tcp[1], tcp[2]});
  return out;
}

double Distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return mju_dist3(a.data(), b.data());
}

StopMeasurement MeasureOne(const std::shared_ptr<const CellModel>& cell, const Config& config,
                           Payload payload, const std::string& extension, const std::string& axis,
                           double share, double rest_distance) {
  const int joint = AxisIndex(axis);
  // the speed limits at `share`, and a travel long enough to cruise well past the stop
  RobotConfig robot = config.robot;
  robot.rail_vmax *= share;
  robot.joint_vmax *= share;
  auto planner = std::make_shared<const Planner>(cell, robot);
  Twin twin(cell, planner, config);
  twin.Reset(0);
  // carry the payload with its tool
  TwinState state = twin.Snapshot();
  state.logic.payload = payload;
  state.logic.mounted_tool = ToolCarrying(cell->cell(), payload);
  twin.Restore(state);

  const JointVector pose = Pose(*planner, extension);
  const double travel = 1.6;  // m (rail) or rad: at full speed > 0.5 s of cruise
  JointVector q0 = pose, q1 = pose;
  q0[joint] -= travel / 2;
  q1[joint] += travel / 2;
  MotionPlan plan;
  plan.segments.push_back(planner->Move(twin.q_ref(), q0, Primitive::kTransfer));
  Segment settle;  // a dwell: the servos settle on the start pose
  settle.q0 = settle.q1 = q0;
  settle.duration = 0.5;
  plan.segments.push_back(settle);
  const Segment run = planner->Move(q0, q1, Primitive::kTransfer);
  plan.segments.push_back(run);
  for (const Segment& s : plan.segments) plan.duration += s.duration;
  // the stop comes during the run's cruise, 0.15 s after its acceleration ends
  const double t_command = plan.segments[0].duration + settle.duration + run.t_accel + 0.15;
  twin.StartAction(plan);

  std::vector<int> geoms = cell->robot_geoms;
  geoms.push_back(cell->geom_tool[twin.mounted_tool()]);
  if (payload != Payload::kNone) geoms.push_back(cell->geom_payload[PayloadIndex(payload) - 1]);
  const double dt = config.env.control_dt;
  auto tick = [&] {
    HumanState h = twin.human();
    h.position = kHumanAway;
    twin.SetHuman(h);
    twin.Tick();
    if (twin.physics_fault()) {
      throw std::runtime_error("commission: the physics failed during the " + axis + " stop");
    }
  };
  TrackedPoints before = Track(twin, geoms);
  while (twin.time() + 0.5 * dt < t_command) {
    before = Track(twin, geoms);
    tick();
  }
  TrackedPoints at = Track(twin, geoms);
  const size_t n = at.at.size();
  std::vector<double> onset(n), travelled(n, 0);
  for (size_t k = 0; k < n; ++k) onset[k] = Distance(at.at[k], before.at[k]) / dt;

  twin.RequestStop(true);
  const double t0 = twin.time();
  std::vector<TrackedPoints> path = {at};
  std::vector<double> times = {t0};
  while (twin.time() < t0 + kStopWindow) {
    tick();
    path.push_back(Track(twin, geoms));
    times.push_back(twin.time());
  }
  // at rest from the first tick after which every point stays within rest_distance of where it
  // ends (the servos' ringing below that is not counted as motion)
  size_t rest = 0;
  for (size_t t = 0; t < path.size(); ++t) {
    for (size_t k = 0; k < n; ++k) {
      if (Distance(path[t].at[k], path.back().at[k]) > rest_distance) rest = t + 1;
    }
  }
  rest = std::min(rest, path.size() - 1);
  for (size_t t = 1; t <= rest; ++t) {
    for (size_t k = 0; k < n; ++k) travelled[k] += Distance(path[t].at[k], path[t - 1].at[k]);
  }
  StopMeasurement r;
  r.payload = payload;
  r.mass_kg = PayloadMass(config.process, payload);
  r.extension = extension;
  r.axis = axis;
  r.speed_share = share;
  r.t_stop_s = config.ssm.t_stop;
  r.stop_time_s = times[rest] - t0;
  r.tcp_speed = onset[n - 1];
  r.tcp_distance = travelled[n - 1];
  size_t worst = 0;
  for (size_t k = 0; k < n; ++k) {
    if (travelled[k] > travelled[worst]) worst = k;
    if (onset[k] > kRatioMinSpeed)
      r.stop_ratio_s = std::max(r.stop_ratio_s, travelled[k] / onset[k]);
  }
  r.worst_distance = travelled[worst];
  r.worst_point = at.names[worst];
  r.worst_speed = *std::max_element(onset.begin(), onset.end());
  return r;
}

}  // namespace

std::vector<StopMeasurement> MeasureStopping(const Config& base, const CommissionSettings& settings,
                                             const std::function<void(int, int)>& progress) {
  for (double share : settings.speed_shares) {
    if (!(share > 0 && share <= 1)) {
      char buf[80];
      std::snprintf(buf, sizeof buf, "commission: a speed share must be in (0, 1], got %g", share);
      throw ConfigError(buf);
    }
  }
  if (!(settings.rest_distance > 0 && settings.rest_distance <= 0.1)) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "commission: the rest distance must be in (0, 0.1] m, got %g",
                  settings.rest_distance);
    throw ConfigError(buf);
  }
  for (const std::string& a : settings.axes) AxisIndex(a);
  for (const std::string& e : settings.extensions) {
    if (e != kCommissionExtensions[0] && e != kCommissionExtensions[1]) {
      throw ConfigError("commission: unknown extension '" + e + "' (short or long)");
    }
  }
  Config config = base;
  config.env.physics = Physics::kDynamic;
  // the constant SSM: with the human away it never slows the robot, and the stop is commanded
  config.ssm.model = SsmModel::kIso15066;
  config.ssm_stopping.table.clear();
  config.human_source = HumanSourceConfig();
  auto cell = CellModel::ForConfig(config.env);
  const int total = static_cast<int>(settings.payloads.size() * settings.extensions.size() *
                                     settings.axes.size() * settings.speed_shares.size());
  std::vector<StopMeasurement> rows;
  for (Payload p : settings.payloads) {
    for (const std::string& e : settings.extensions) {
      for (const std::string& a : settings.axes) {
        for (double share : settings.speed_shares) {
          rows.push_back(MeasureOne(cell, config, p, e, a, share, settings.rest_distance));
          if (progress) progress(static_cast<int>(rows.size()), total);
        }
      }
    }
  }
  return rows;
}

}  // namespace hrc
