// What a cell description's numbers decide, checked before any work (docs/cells.md#checks): that
// every action can become valid and that the order can be completed from the initial state.
// Pure logic: no MuJoCo.
#ifndef HRC_TWIN_CELL_CHECK_H_
#define HRC_TWIN_CELL_CHECK_H_

#include "hrc/twin/process.h"

namespace hrc {

// The largest number of line states the completion search visits before it gives up proving
// (a description it cannot decide within them passes: the interval check has found no blocker).
inline constexpr long kMaxCheckStates = 200000;

// Checks that every action of the cell of `process` can become valid with its numbers: an
// interval relaxation (every variable's reachable range, growing by every action's and every
// human task's effects while their conditions may hold) finds the actions none of whose
// variants can ever hold. Throws CellError with the description's file:line, the action and
// condition at fault and the reachable ranges of what it reads. Apps check the description's
// own numbers (CheckEnvironment): a configuration may make an action moot (an order without B
// crates never fills a B box) without the description being wrong.
void CheckActions(const Process& process);

// Checks that the order of the cell of `process` can complete with its numbers: the same
// relaxation finds an order condition that can never hold (naming the rows that change its
// variables), and a search over the line states reachable by the robot's actions and the
// human's task effects (each applied whole) proves that a state completing the order is
// reachable (refusing, when every reachable state has been seen, with the unmet conditions and
// the furthest state). Throws CellError naming the order's file:line.
void CheckOrder(const Process& process);

// Both checks with the numbers of `process`.
void CheckCell(const Process& process);

}  // namespace hrc

#endif  // HRC_TWIN_CELL_CHECK_H_
