#include "hrc/twin/human_task.h"

namespace hrc {
namespace {

using H = HumanConfig;

// the table: order here is the task index
const std::array<HumanTaskDef, kNumHumanTasks> kTasks = {{
    {"restock A",
     HumanEffect::kRestock,
     kTypeA,
     TaskWeight::kRestock,
     2,
     {{{kZoneShelf, &H::pick_s}, {kZoneFeederA, &H::load_s}}}},
    {"restock B",
     HumanEffect::kRestock,
     kTypeB,
     TaskWeight::kRestock,
     2,
     {{{kZoneShelf, &H::pick_s}, {kZoneFeederB, &H::load_s}}}},
    {"close lid L",
     HumanEffect::kCloseLid,
     kLeft,
     TaskWeight::kCloseLid,
     1,
     {{{kZoneSlotL, &H::close_lid_s}}}},
    {"close lid R",
     HumanEffect::kCloseLid,
     kRight,
     TaskWeight::kCloseLid,
     1,
     {{{kZoneSlotR, &H::close_lid_s}}}},
    {"bring box L",
     HumanEffect::kBringBox,
     kLeft,
     TaskWeight::kBringBox,
     2,
     {{{kZoneBoxStack, &H::pick_s}, {kZoneSlotL, &H::place_box_s}}}},
    {"bring box R",
     HumanEffect::kBringBox,
     kRight,
     TaskWeight::kBringBox,
     2,
     {{{kZoneBoxStack, &H::pick_s}, {kZoneSlotR, &H::place_box_s}}}},
    {"desk work", HumanEffect::kNone, 0, TaskWeight::kDesk, 1, {{{kZoneDesk, &H::desk_s}}}},
}};

}  // namespace

const std::array<HumanTaskDef, kNumHumanTasks>& HumanTaskTable() { return kTasks; }

const char* HumanTaskName(int task) {
  return (task >= 0 && task < kNumHumanTasks) ? kTasks[task].name : "?";
}

}  // namespace hrc
