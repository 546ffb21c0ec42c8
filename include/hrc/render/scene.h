// The scene of a twin for drawing: geom colours and visibility, mocap poses and the robot's
// pose, derived from the twin's logical state on a model copy and data of the view's own. The
// twin's physics model and data are never written.
#ifndef HRC_RENDER_SCENE_H_
#define HRC_RENDER_SCENE_H_

#include <mujoco/mujoco.h>

#include <vector>

#include "hrc/twin/cell_model.h"
#include "hrc/twin/twin.h"

namespace hrc {

// A view of one cell. Not thread-safe: one thread updates and draws it.
class SceneView {
 public:
  // Makes the view's model copy and data for `cell` (which must outlive the view).
  explicit SceneView(const CellModel& cell);
  ~SceneView();
  SceneView(const SceneView&) = delete;
  SceneView& operator=(const SceneView&) = delete;

  // Draws the state of `twin` (a twin of the same cell) into the view: robot pose, human,
  // boxes, crates, tools, pieces and payloads; then computes the view's kinematics.
  void Update(const Twin& twin);

  const mjModel* model() const { return model_; }
  mjData* data() { return data_; }

 private:
  const CellModel& cell_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  std::vector<mjtNum> home_mocap_pos_;  // mocap positions of the MJCF (objects in place)
};

}  // namespace hrc

#endif  // HRC_RENDER_SCENE_H_
