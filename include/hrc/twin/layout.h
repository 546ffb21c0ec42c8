// The cell layout: the places the robot and the human work at (the cell description's stations and
// zones), read from their sites in the MJCF at load (docs/DESIGN.md#the-cell). Nothing in C++
// repeats a coordinate of the cell.
#ifndef HRC_TWIN_LAYOUT_H_
#define HRC_TWIN_LAYOUT_H_

#include <array>
#include <vector>

namespace hrc {

using Point2 = std::array<double, 2>;
using Point3 = std::array<double, 3>;

// No zone: the human walks between zones.
inline constexpr int kZoneNone = -1;

// The MJCF site whose position is the TCP target of the robot's home (tucked) pose.
inline constexpr const char* kRobotHomeSite = "robot_home";

// Where the cell's stations are, in the world frame, as read from the MJCF.
struct CellLayout {
  std::vector<Point3> place;  // robot work points: the cell's stations' sites, in station order
  std::vector<Point2> zone;   // human work points on the floor: the cell's zones' sites
  Point3 robot_home{};        // TCP target of the home pose
  double rail_min = 0, rail_max = 0;  // carriage travel: range of joint 'rail'
  double rail_y = 0;                  // the carriage's line over the floor (body pos)
  Point3 human_half{};                // half-extents of geom 'human' (a floor box)
  // the floor the human may walk on: plane geom 'floor' if the model has one, else unbounded
  Point2 floor_min{-1e9, -1e9}, floor_max{1e9, 1e9};
};

}  // namespace hrc

#endif  // HRC_TWIN_LAYOUT_H_
