# The palletizing cell (docs/cells.md): two part types A and B from two feeders into boxes in two
# slots, closed boxes into a crate per type, full crates out to a pallet; a component gripper and
# a crate gripper on a rack. The operator restocks the feeders, closes full boxes, brings empty
# boxes and does desk work.
cell: palletizing
mjcf: ../../mjcf/cell.xml

# numbers the rows below use; `key` binds one to a configuration key (overridable with --set)
parameters:
  - {name: box_capacity, key: process.box_capacity}
  - {name: crate_capacity, key: process.crate_capacity}
  - {name: feeder_capacity, key: process.feeder_capacity}
  - {name: feeder_initial, key: process.feeder_initial}
  - {name: order_a, key: process.order_crates_a}
  - {name: order_b, key: process.order_crates_b}
  - {name: low_feeder_level, key: human.low_feeder_level}
  - {name: low_feeder_boost, key: human.low_feeder_boost}

parts: [A, B]

tools:
  - {name: component_gripper, geom: tool_component, rack: rack_tool_component}
  - {name: crate_gripper, geom: tool_crate, rack: rack_tool_crate}

# the robot's work points (MJCF sites)
stations:
  - {name: feeder_A, site: robot_feeder_a, label: feeder A}
  - {name: feeder_B, site: robot_feeder_b, label: feeder B}
  - {name: slot_L_piece, site: robot_slot_l_piece, label: slot L (piece)}
  - {name: slot_R_piece, site: robot_slot_r_piece, label: slot R (piece)}
  - {name: slot_L_box, site: robot_slot_l_box, label: slot L (box)}
  - {name: slot_R_box, site: robot_slot_r_box, label: slot R (box)}
  - {name: crate_A_box, site: robot_crate_a_box, label: crate A (box)}
  - {name: crate_B_box, site: robot_crate_b_box, label: crate B (box)}
  - {name: crate_A, site: robot_crate_a, label: crate A}
  - {name: crate_B, site: robot_crate_b, label: crate B}
  - {name: pallet_A, site: robot_pallet_a, label: pallet A}
  - {name: pallet_B, site: robot_pallet_b, label: pallet B}
  - {name: stack_A, site: robot_stack_a, label: crate stack A}
  - {name: stack_B, site: robot_stack_b, label: crate stack B}
  - {name: rack_component, site: robot_rack_component, label: rack (component gripper)}
  - {name: rack_crate, site: robot_rack_crate, label: rack (crate gripper)}

# the human's work points (MJCF sites); `bench`: shared with the robot
zones:
  - {name: feeder_A, site: human_feeder_a, label: feeder A, bench: true}
  - {name: slot_L, site: human_slot_l, label: slot L, bench: true}
  - {name: slot_R, site: human_slot_r, label: slot R, bench: true}
  - {name: feeder_B, site: human_feeder_b, label: feeder B, bench: true}
  - {name: shelf, site: human_shelf, label: shelf}
  - {name: box_stack, site: human_box_stack, label: box stack}
  - {name: desk, site: human_desk, label: desk}

# the line's state: sources and containers declare theirs (NAME.level; NAME.present, .fill,
# .type, .closed), counters the rest
sources:
  - {name: feeder_A, part: A, capacity: feeder_capacity, initial: feeder_initial, refilled_by: restock A}
  - {name: feeder_B, part: B, capacity: feeder_capacity, initial: feeder_initial, refilled_by: restock B}
containers:
  - {name: box_L, holds: [A, B], capacity: box_capacity, present: true, single_type: true, lid: true}
  - {name: box_R, holds: [A, B], capacity: box_capacity, present: true, single_type: true, lid: true}
  - {name: crate_A, holds: [box_L, box_R], capacity: crate_capacity, away: true}
  - {name: crate_B, holds: [box_L, box_R], capacity: crate_capacity, away: true}
counters:
  - {name: shipped_A, max: order_a}
  - {name: shipped_B, max: order_b}
  - {name: started_A, max: order_a * crate_capacity}
  - {name: started_B, max: order_b * crate_capacity}
  - {name: placed_A, max: order_a * crate_capacity * box_capacity}
  - {name: placed_B, max: order_b * crate_capacity * box_capacity}
  - {name: delivered, max: (order_a + order_b) * crate_capacity}

# the robot's actions, in the order of the action table; an action is valid when its tool is
# mounted and any of its variants' conditions hold (the first that holds runs); each visit's
# effects happen when its dwell ends
actions:
  - name: A->L
    tool: component_gripper
    variants: &piece_to_box
      - when: [feeder_A.level > 0, box_L.present == 1, box_L.closed == 0, box_L.fill < box_capacity, box_L.type == A]
        visits: &a_to_l
          - {station: feeder_A, dwell: grasp, payload: piece, effects: [feeder_A.level -= 1]}
          - station: slot_L_piece
            dwell: release
            payload: none
            effects:
              - {when: [box_L.type == none], do: [box_L.type = A, started_A += 1]}
              - {do: [box_L.fill += 1, placed_A += 1]}
      - when: [feeder_A.level > 0, box_L.present == 1, box_L.closed == 0, box_L.fill < box_capacity, box_L.type == none, started_A < order_a * crate_capacity]
        visits: *a_to_l
  - name: A->R
    tool: component_gripper
    variants:
      - when: [feeder_A.level > 0, box_R.present == 1, box_R.closed == 0, box_R.fill < box_capacity, box_R.type == A]
        visits: &a_to_r
          - {station: feeder_A, dwell: grasp, payload: piece, effects: [feeder_A.level -= 1]}
          - station: slot_R_piece
            dwell: release
            payload: none
            effects:
              - {when: [box_R.type == none], do: [box_R.type = A, started_A += 1]}
              - {do: [box_R.fill += 1, placed_A += 1]}
      - when: [feeder_A.level > 0, box_R.present == 1, box_R.closed == 0, box_R.fill < box_capacity, box_R.type == none, started_A < order_a * crate_capacity]
        visits: *a_to_r
  - name: B->L
    tool: component_gripper
    variants:
      - when: [feeder_B.level > 0, box_L.present == 1, box_L.closed == 0, box_L.fill < box_capacity, box_L.type == B]
        visits: &b_to_l
          - {station: feeder_B, dwell: grasp, payload: piece, effects: [feeder_B.level -= 1]}
          - station: slot_L_piece
            dwell: release
            payload: none
            effects:
              - {when: [box_L.type == none], do: [box_L.type = B, started_B += 1]}
              - {do: [box_L.fill += 1, placed_B += 1]}
      - when: [feeder_B.level > 0, box_L.present == 1, box_L.closed == 0, box_L.fill < box_capacity, box_L.type == none, started_B < order_b * crate_capacity]
        visits: *b_to_l
  - name: B->R
    tool: component_gripper
    variants:
      - when: [feeder_B.level > 0, box_R.present == 1, box_R.closed == 0, box_R.fill < box_capacity, box_R.type == B]
        visits: &b_to_r
          - {station: feeder_B, dwell: grasp, payload: piece, effects: [feeder_B.level -= 1]}
          - station: slot_R_piece
            dwell: release
            payload: none
            effects:
              - {when: [box_R.type == none], do: [box_R.type = B, started_B += 1]}
              - {do: [box_R.fill += 1, placed_B += 1]}
      - when: [feeder_B.level > 0, box_R.present == 1, box_R.closed == 0, box_R.fill < box_capacity, box_R.type == none, started_B < order_b * crate_capacity]
        visits: *b_to_r
  - name: L->crate
    tool: crate_gripper
    variants:
      - when: [box_L.present == 1, box_L.closed == 1, box_L.type == A, crate_A.fill < crate_capacity]
        visits:
          - {station: slot_L_box, dwell: grasp, payload: box, effects: [box_L.present = 0, box_L.fill = 0, box_L.type = none, box_L.closed = 0]}
          - {station: crate_A_box, dwell: release, payload: none, effects: [crate_A.fill += 1, delivered += 1]}
      - when: [box_L.present == 1, box_L.closed == 1, box_L.type == B, crate_B.fill < crate_capacity]
        visits:
          - {station: slot_L_box, dwell: grasp, payload: box, effects: [box_L.present = 0, box_L.fill = 0, box_L.type = none, box_L.closed = 0]}
          - {station: crate_B_box, dwell: release, payload: none, effects: [crate_B.fill += 1, delivered += 1]}
  - name: R->crate
    tool: crate_gripper
    variants:
      - when: [box_R.present == 1, box_R.closed == 1, box_R.type == A, crate_A.fill < crate_capacity]
        visits:
          - {station: slot_R_box, dwell: grasp, payload: box, effects: [box_R.present = 0, box_R.fill = 0, box_R.type = none, box_R.closed = 0]}
          - {station: crate_A_box, dwell: release, payload: none, effects: [crate_A.fill += 1, delivered += 1]}
      - when: [box_R.present == 1, box_R.closed == 1, box_R.type == B, crate_B.fill < crate_capacity]
        visits:
          - {station: slot_R_box, dwell: grasp, payload: box, effects: [box_R.present = 0, box_R.fill = 0, box_R.type = none, box_R.closed = 0]}
          - {station: crate_B_box, dwell: release, payload: none, effects: [crate_B.fill += 1, delivered += 1]}
  - name: crate out
    tool: crate_gripper
    variants:
      - when: [crate_A.fill >= crate_capacity, shipped_A < order_a]
        visits:
          - {station: crate_A, dwell: grasp, payload: crate, effects: [crate_A.away = 1]}
          - {station: pallet_A, dwell: release, payload: none, effects: [crate_A.fill = 0, shipped_A += 1]}
          - {station: stack_A, dwell: grasp, payload: crate}
          - {station: crate_A, dwell: release, payload: none, effects: [crate_A.away = 0]}
      - when: [crate_B.fill >= crate_capacity, shipped_B < order_b]
        visits:
          - {station: crate_B, dwell: grasp, payload: crate, effects: [crate_B.away = 1]}
          - {station: pallet_B, dwell: release, payload: none, effects: [crate_B.fill = 0, shipped_B += 1]}
          - {station: stack_B, dwell: grasp, payload: crate}
          - {station: crate_B, dwell: release, payload: none, effects: [crate_B.away = 0]}
  - name: tool change
    role: tool_change
    variants:
      - when: [tool == component_gripper]
        visits:
          - {station: rack_component, dwell: tool_lock, primitive: release, tool: detach}
          - {station: rack_crate, dwell: tool_lock, primitive: grasp, tool: crate_gripper}
      - when: [tool == crate_gripper]
        visits:
          - {station: rack_crate, dwell: tool_lock, primitive: release, tool: detach}
          - {station: rack_component, dwell: tool_lock, primitive: grasp, tool: component_gripper}
  - {name: wait, role: wait}

# the human: per-episode weights (one draw each, in this order), then the tasks; a task's
# weight is its group's, 0 unless `when` holds, scaled by `deficit` if given
human:
  start: desk
  idle_task: desk work
  weights:
    - {name: restock, range: human.weight_restock}
    - {name: close_lid, range: human.weight_close_lid}
    - {name: bring_box, range: human.weight_bring_box}
    - {name: desk, range: human.weight_desk}
  tasks:
    - name: restock A
      weight: restock
      when: [feeder_A.level < feeder_capacity]
      deficit: {level: feeder_A.level, capacity: feeder_capacity, boost: low_feeder_boost, below: low_feeder_level}
      legs: [{zone: shelf, work: human.pick_s}, {zone: feeder_A, work: human.load_s}]
      effects: [feeder_A.level = feeder_capacity]
    - name: restock B
      weight: restock
      when: [feeder_B.level < feeder_capacity]
      deficit: {level: feeder_B.level, capacity: feeder_capacity, boost: low_feeder_boost, below: low_feeder_level}
      legs: [{zone: shelf, work: human.pick_s}, {zone: feeder_B, work: human.load_s}]
      effects: [feeder_B.level = feeder_capacity]
    - name: close lid L
      weight: close_lid
      when: [box_L.present == 1, box_L.closed == 0, box_L.fill >= box_capacity]
      legs: [{zone: slot_L, work: human.close_lid_s}]
      effects: [{when: [box_L.present == 1, box_L.fill >= box_capacity], do: [box_L.closed = 1]}]
    - name: close lid R
      weight: close_lid
      when: [box_R.present == 1, box_R.closed == 0, box_R.fill >= box_capacity]
      legs: [{zone: slot_R, work: human.close_lid_s}]
      effects: [{when: [box_R.present == 1, box_R.fill >= box_capacity], do: [box_R.closed = 1]}]
    - name: bring box L
      weight: bring_box
      when: [box_L.present == 0]
      legs: [{zone: box_stack, work: human.pick_s}, {zone: slot_L, work: human.place_box_s}]
      effects: [{when: [box_L.present == 0], do: [box_L.present = 1, box_L.fill = 0, box_L.type = none, box_L.closed = 0]}]
    - name: bring box R
      weight: bring_box
      when: [box_R.present == 0]
      legs: [{zone: box_stack, work: human.pick_s}, {zone: slot_R, work: human.place_box_s}]
      effects: [{when: [box_R.present == 0], do: [box_R.present = 1, box_R.fill = 0, box_R.type = none, box_R.closed = 0]}]
    - name: desk work
      weight: desk
      legs: [{zone: desk, work: human.desk_s}]

# the order: done when every condition holds; rewards name what completed work counts
order:
  complete: [shipped_A >= order_a, shipped_B >= order_b]
  rewards:
    - {key: piece, count: placed_A + placed_B, total: (order_a + order_b) * crate_capacity * box_capacity}
    - {key: box, count: delivered, total: (order_a + order_b) * crate_capacity, progress: true}
    - {key: crate, count: shipped_A + shipped_B, total: order_a + order_b, progress: true}

# the line's observation fields (one expression per value; raw [lo, hi] maps onto [-1, 1])
observation:
  - {group: line, name: feeder_level, values: [feeder_A.level, feeder_B.level], range: [0, 12], doc: "pieces at feeder A, B"}
  - {group: line, name: slot_present, values: [box_L.present, box_R.present], doc: "a box is in slot L, R"}
  - {group: line, name: slot_fill, values: [box_L.fill / box_capacity, box_R.fill / box_capacity], doc: "fill of the box in slot L, R (fraction of capacity)"}
  - {group: line, name: slot_type_a, values: [box_L.type == A, box_R.type == A], doc: "the box in slot L, R holds type A"}
  - {group: line, name: slot_type_b, values: [box_L.type == B, box_R.type == B], doc: "the box in slot L, R holds type B"}
  - {group: line, name: slot_closed, values: [box_L.closed, box_R.closed], doc: "the box in slot L, R is closed"}
  - {group: line, name: crate_fill, values: [crate_A.fill / crate_capacity, crate_B.fill / crate_capacity], doc: "fill of crate A, B (fraction of capacity)"}
  - {group: process, name: crates_shipped, values: ["shipped_A / max(1, order_a)", "shipped_B / max(1, order_b)"], doc: "crates of A, B shipped (fraction of the order)"}
  - {group: process, name: boxes_to_start, values: ["(order_a * crate_capacity - started_A) / (order_a * crate_capacity)", "(order_b * crate_capacity - started_B) / (order_b * crate_capacity)"], doc: "boxes of A, B the order still needs started (fraction of the order)"}

# what the scene shows: `count` numbered geoms PREFIX0.. (shown while `shown`), single geoms and
# mocap bodies shown while their expression is nonzero
display:
  - {count: feeder_a_p, value: feeder_A.level}
  - {count: feeder_b_p, value: feeder_B.level}
  - {body: box_l, shown: box_L.present}
  - {count: box_l_p, value: box_L.fill, shown: box_L.present, colour: box_L.type == B, colour_of: [feeder_a_p0, feeder_b_p0]}
  - {geom: lid_l, shown: box_L.present * box_L.closed}
  - {body: box_r, shown: box_R.present}
  - {count: box_r_p, value: box_R.fill, shown: box_R.present, colour: box_R.type == B, colour_of: [feeder_a_p0, feeder_b_p0]}
  - {geom: lid_r, shown: box_R.present * box_R.closed}
  - {body: crate_a, shown: crate_A.away == 0}
  - {count: crate_a_b, value: crate_A.fill}
  - {body: crate_b, shown: crate_B.away == 0}
  - {count: crate_b_b, value: crate_B.fill}
  - {count: pallet_a_c, value: shipped_A}
  - {count: pallet_b_c, value: shipped_B}
