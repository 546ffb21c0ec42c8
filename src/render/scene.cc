#include "hrc/render/scene.h"

#include <algorithm>

namespace hrc {
namespace {

constexpr double kParkZ = -5.0;  // below the floor: out of view

void SetAlpha(mjModel* m, int geom, bool visible) { m->geom_rgba[4 * geom + 3] = visible ? 1 : 0; }

}  // namespace

SceneView::SceneView(const CellModel& cell) : cell_(cell) {
  model_ = mj_copyModel(nullptr, cell.model());
  data_ = mj_makeData(model_);
  mj_resetData(model_, data_);
  home_mocap_pos_.assign(data_->mocap_pos, data_->mocap_pos + 3 * model_->nmocap);
}

SceneView::~SceneView() {
  mj_deleteData(data_);
  mj_deleteModel(model_);
}

void SceneView::Update(const Twin& twin) {
  const CellModel& c = cell_;
  mjModel* m = model_;
  // mocap bodies: at their MJCF place, or parked out of view
  auto place = [&](int mocap, bool shown) {
    for (int i = 0; i < 3; ++i) data_->mocap_pos[3 * mocap + i] = home_mocap_pos_[3 * mocap + i];
    if (!shown) data_->mocap_pos[3 * mocap + 2] = kParkZ;
  };
  const ProcessState& state = twin.state();
  const Process& process = twin.process();
  const Point2& h = twin.human().position;
  data_->mocap_pos[3 * c.mocap_human] = h[0];
  data_->mocap_pos[3 * c.mocap_human + 1] = h[1];
  data_->mocap_pos[3 * c.mocap_human + 2] = c.layout().human_half[2];
  // the line: the cell description's display rows
  const std::vector<DisplayDef>& rows = process.cell().display();
  for (size_t r = 0; r < rows.size(); ++r) {
    const DisplayIds& ids = c.display[r];
    const int row = static_cast<int>(r);
    const double value = process.DisplayValue(state, row, 0);
    switch (rows[r].kind) {
      case DisplayDef::kCount: {
        const bool shown = rows[r].shown.empty() || process.DisplayValue(state, row, 1) != 0;
        int colour_of = -1;
        if (!ids.colour_of.empty()) {
          const int k = static_cast<int>(process.DisplayValue(state, row, 2));
          colour_of = ids.colour_of[std::clamp(k, 0, static_cast<int>(ids.colour_of.size()) - 1)];
        }
        for (size_t k = 0; k < ids.geoms.size(); ++k) {
          const int g = ids.geoms[k];
          SetAlpha(m, g, shown && static_cast<double>(k) < value);
          if (colour_of >= 0) {
            for (int j = 0; j < 3; ++j) m->geom_rgba[4 * g + j] = m->geom_rgba[4 * colour_of + j];
          }
        }
        break;
      }
      case DisplayDef::kShown:
        SetAlpha(m, ids.geoms[0], value != 0);
        break;
      case DisplayDef::kBody:
        place(ids.mocap, value != 0);
        break;
    }
  }
  // tools: on the flange when mounted, else on the rack
  for (size_t i = 0; i < c.geom_tool.size(); ++i) {
    const int tool = static_cast<int>(i);
    SetAlpha(m, c.geom_tool[i], twin.mounted_tool() == tool);
    if (c.mocap_rack_tool[i] >= 0) place(c.mocap_rack_tool[i], twin.mounted_tool() != tool);
  }
  SetAlpha(m, c.geom_payload[0], twin.payload() == Payload::kPiece);
  SetAlpha(m, c.geom_payload[1], twin.payload() == Payload::kBox);
  SetAlpha(m, c.geom_payload[2], twin.payload() == Payload::kCrate);
  // the robot as the twin has it
  mju_copy(data_->qpos, twin.data()->qpos, m->nq);
  mj_kinematics(m, data_);
  mj_camlight(m, data_);
}

}  // namespace hrc
