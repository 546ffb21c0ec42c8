// The cell layout: the places the robot and the human work at, named in one table each and read
// from named sites of the MJCF at load (docs/DESIGN.md#the-cell). Nothing in C++ repeats a
// coordinate of the cell.
#ifndef HRC_TWIN_LAYOUT_H_
#define HRC_TWIN_LAYOUT_H_

#include <array>

namespace hrc {

using Point2 = std::array<double, 2>;
using Point3 = std::array<double, 3>;

// Places the robot works at. The work point is where the TCP grasps or releases.
enum Place : int {
  kPlaceFeederA = 0,
  kPlaceFeederB,
  kPlaceSlotLPiece,
  kPlaceSlotRPiece,
  kPlaceSlotLBox,
  kPlaceSlotRBox,
  kPlaceCrateABox,
  kPlaceCrateBBox,
  kPlaceCrateA,
  kPlaceCrateB,
  kPlacePalletA,
  kPlacePalletB,
  kPlaceStackA,
  kPlaceStackB,
  kPlaceRackComponent,
  kPlaceRackCrate,
  kNumPlaces
};

// Places the human works at.
enum HumanZone : int {
  kZoneFeederA = 0,
  kZoneSlotL,
  kZoneSlotR,
  kZoneFeederB,
  kZoneShelf,
  kZoneBoxStack,
  kZoneDesk,
  kNumHumanZones,
  kZoneNone = -1
};

// One row of a place table: the MJCF site that marks it and a readable name.
struct PlaceInfo {
  const char* site;
  const char* name;
};

// Returns the table of robot places, indexed by Place.
const std::array<PlaceInfo, kNumPlaces>& PlaceTable();

// Returns the table of human work zones, indexed by HumanZone.
const std::array<PlaceInfo, kNumHumanZones>& HumanZoneTable();

// The MJCF site whose position is the TCP target of the robot's home (tucked) pose.
inline constexpr const char* kRobotHomeSite = "robot_home";

// Where the cell's stations are, in the world frame, as read from the MJCF.
struct CellLayout {
  std::array<Point3, kNumPlaces> place{};     // robot work points (sites robot_*)
  std::array<Point2, kNumHumanZones> zone{};  // human work points on the floor (sites human_*)
  Point3 robot_home{};                        // TCP target of the home pose
  double rail_min = 0, rail_max = 0;          // carriage travel: range of joint 'rail'
  double rail_y = 0;                          // the carriage's line over the floor (body pos)
  Point3 human_half{};                        // half-extents of geom 'human' (a floor box)
  // the floor the human may walk on: plane geom 'floor' if the model has one, else unbounded
  Point2 floor_min{-1e9, -1e9}, floor_max{1e9, 1e9};
};

}  // namespace hrc

#endif  // HRC_TWIN_LAYOUT_H_
