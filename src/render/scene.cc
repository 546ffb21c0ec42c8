#include "hrc/render/scene.h"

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
  const Point2& h = twin.human().position;
  data_->mocap_pos[3 * c.mocap_human] = h[0];
  data_->mocap_pos[3 * c.mocap_human + 1] = h[1];
  data_->mocap_pos[3 * c.mocap_human + 2] = c.layout().human_half[2];
  for (int i = 0; i < 2; ++i) {
    const BoxSlot& b = state.slot[i];
    place(c.mocap_box[i], b.present);
    const int colour_of = c.geom_feeder_pieces[b.type == kTypeB ? kTypeB : kTypeA][0];
    for (size_t k = 0; k < c.geom_box_pieces[i].size(); ++k) {
      int g = c.geom_box_pieces[i][k];
      SetAlpha(m, g, b.present && static_cast<int>(k) < b.fill);
      for (int j = 0; j < 3; ++j) m->geom_rgba[4 * g + j] = m->geom_rgba[4 * colour_of + j];
    }
    SetAlpha(m, c.geom_lid[i], b.present && b.closed);
    for (size_t k = 0; k < c.geom_feeder_pieces[i].size(); ++k) {
      SetAlpha(m, c.geom_feeder_pieces[i][k], static_cast<int>(k) < state.feeder[i]);
    }
    place(c.mocap_crate[i], !twin.crate_away(i));
    for (size_t k = 0; k < c.geom_crate_boxes[i].size(); ++k) {
      SetAlpha(m, c.geom_crate_boxes[i][k], static_cast<int>(k) < state.crate[i]);
    }
    for (size_t k = 0; k < c.geom_shipped[i].size(); ++k) {
      SetAlpha(m, c.geom_shipped[i][k], static_cast<int>(k) < state.shipped[i]);
    }
    // tools: on the flange when mounted, else on the rack
    SetAlpha(m, c.geom_tool[i], twin.mounted_tool() == i);
    place(c.mocap_rack_tool[i], twin.mounted_tool() != i);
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
