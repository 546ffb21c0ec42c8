// Robot motion: station poses from IK, motion primitives and time-parameterized trajectories.
#ifndef HRC_TWIN_MOTION_H_
#define HRC_TWIN_MOTION_H_

#include <array>
#include <memory>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/twin/cell_model.h"
#include "hrc/twin/process.h"

namespace hrc {

// One joint-space segment with a synchronized trapezoidal velocity profile (a dwell if q0 == q1).
struct Segment {
  JointVector q0{}, q1{};
  double duration = 0;  // at override 1
  double t_accel = 0;   // acceleration phase of the normalized profile
  double s_accel = 0;   // profile acceleration, 1/s^2
  Primitive primitive = Primitive::kTransfer;
  // a dwell that ends a visit: the action's variant and the visit whose effects its end applies
  // (-1: none)
  int variant = -1, visit = -1;
  // the robot's work point (a station) for SSM-aware policies (-1: none)
  int place = -1;

  // Returns the path parameter s in [0, 1] at time `t` and its rate `sdot`.
  void Profile(double t, double* s, double* sdot) const;
};

template <typename V>
void Fields(V& v, Segment& s) {
  v(s.q0, s.q1, s.duration, s.t_accel, s.s_accel, s.primitive, s.variant, s.visit, s.place);
}

// The motion plan of one high-level action.
struct MotionPlan {
  int action = -1;  // -1: none
  std::vector<Segment> segments;
  double duration = 0;  // at override 1
};

template <typename V>
void Fields(V& v, MotionPlan& s) {
  v(s.action, s.segments, s.duration);
}

// Plans robot actions from precomputed station poses. Immutable after construction; safe to
// share between threads.
class Planner {
 public:
  // Solves IK for every place at load time. Throws ModelError if a place is out of reach.
  Planner(std::shared_ptr<const CellModel> cell, const RobotConfig& config);

  // Returns the safe home (tucked) joint vector with the rail at `rail_x`.
  JointVector Home(double rail_x) const;

  // Plans `variant` of `action` (Process::Variant) from home at `rail_x`, visiting its
  // stations. The wait action has no segments.
  MotionPlan Plan(int action, int variant, double rail_x) const;

  // Returns the world work point of `place` (from the cell's layout).
  const Point3& PlacePoint(int place) const { return cell_->layout().place[place]; }

  // Returns the pose above and at the work point of `place`.
  const JointVector& Above(int place) const { return above_[place]; }
  const JointVector& At(int place) const { return at_[place]; }

  // Builds a segment from q0 to q1 under the joint limits (exposed for tests).
  Segment Move(const JointVector& q0, const JointVector& q1, Primitive primitive) const;

 private:
  std::shared_ptr<const CellModel> cell_;
  RobotConfig config_;
  JointVector home_arm_{};
  std::vector<JointVector> above_, at_;  // per station
};

}  // namespace hrc

#endif  // HRC_TWIN_MOTION_H_
