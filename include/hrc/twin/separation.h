// Separation geometry on MuJoCo's geoms: the bounding capsules the SSM measures the robot by
// (docs/DESIGN.md#speed-and-separation-monitoring).
#ifndef HRC_TWIN_SEPARATION_H_
#define HRC_TWIN_SEPARATION_H_

#include <mujoco/mujoco.h>

#include "hrc/twin/ssm.h"

namespace hrc {

// Returns the bounding capsule of geom `g` of model `m` at its pose in `d` (a box: along its
// longest axis, with the radius covering its cross-section).
Capsule GeomCapsule(const mjModel* m, const mjData* d, int g);

}  // namespace hrc

#endif  // HRC_TWIN_SEPARATION_H_
