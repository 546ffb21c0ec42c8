# The kitting cell (docs/cells.md walks through it): three part types A, B, C from three bins
# into kit trays in two slots, each kit two A, one B and one C; the operator inspects every full
# kit before the robot moves it to the outbound conveyor, refills the bins and brings empty
# trays. One gripper, no tool change. The bins and the kit slots alternate along the bench, so
# the operator's work is always next to the robot's.
cell: kitting
mjcf: ../../mjcf/kitting.xml

# the cell's own numbers: cell.NAME=VALUE overrides one (hrc_train --set cell.kits=10)
parameters:
  - {name: kits, value: 6, range: [1, 50]}          # kits in the order
  - {name: bin_capacity, value: 8, range: [1, 8]}   # parts per bin (the MJCF shows 8)
  - {name: need_A, value: 2, range: [1, 2]}         # parts of each type per kit (the MJCF shows
  - {name: need_B, value: 1, range: [1, 1]}         # two A, one B, one C)
  - {name: need_C, value: 1, range: [1, 1]}
  - {name: low_bin_level, value: 2, range: [0, 8]}  # a bin this low is refilled first...
  - {name: low_bin_boost, value: 3, range: [1, 10]} # ...this many times as likely

parts: [A, B, C]

tools:
  - {name: gripper, geom: tool_component}

stations:
  - {name: bin_A, site: robot_bin_a, label: bin A}
  - {name: bin_B, site: robot_bin_b, label: bin B}
  - {name: bin_C, site: robot_bin_c, label: bin C}
  - {name: kit_L, site: robot_kit_l, label: kit L (part)}
  - {name: kit_R, site: robot_kit_r, label: kit R (part)}
  - {name: kit_L_tray, site: robot_kit_l_tray, label: kit L (tray)}
  - {name: kit_R_tray, site: robot_kit_r_tray, label: kit R (tray)}
  - {name: outbound, site: robot_outbound, label: outbound}

zones:
  - {name: bin_A, site: human_bin_a, label: bin A, bench: true}
  - {name: kit_L, site: human_kit_l, label: kit L, bench: true}
  - {name: bin_B, site: human_bin_b, label: bin B, bench: true}
  - {name: kit_R, site: human_kit_r, label: kit R, bench: true}
  - {name: bin_C, site: human_bin_c, label: bin C, bench: true}
  - {name: shelf, site: human_shelf, label: shelf}
  - {name: tray_stack, site: human_tray_stack, label: tray stack}
  - {name: desk, site: human_desk, label: desk}

sources:
  - {name: bin_A, part: A, capacity: bin_capacity, refilled_by: refill A}
  - {name: bin_B, part: B, capacity: bin_capacity, refilled_by: refill B}
  - {name: bin_C, part: C, capacity: bin_capacity, refilled_by: refill C}
containers:
  # a tray: present or not, its parts in all and of each type, inspected or not
  - {name: kit_L, holds: [A, B, C], capacity: need_A + need_B + need_C, present: true, per_part: true, flags: [inspected]}
  - {name: kit_R, holds: [A, B, C], capacity: need_A + need_B + need_C, present: true, per_part: true, flags: [inspected]}
counters:
  - {name: started, max: kits}   # kits that received a first part
  - {name: placed, max: kits * (need_A + need_B + need_C)}
  - {name: shipped, max: kits}

actions:
  - name: A->L
    tool: gripper
    variants:
      # a started kit, else a new one while the order needs one
      - when: [bin_A.level > 0, kit_L.present == 1, kit_L.inspected == 0, kit_L.A < need_A, kit_L.fill > 0]
        visits: &a_to_l
          - {station: bin_A, dwell: grasp, payload: piece, effects: [bin_A.level -= 1]}
          - station: kit_L
            dwell: release
            payload: none
            effects:
              - {when: [kit_L.fill == 0], do: [started += 1]}
              - {do: [kit_L.A += 1, kit_L.fill += 1, placed += 1]}
      - when: [bin_A.level > 0, kit_L.present == 1, kit_L.fill == 0, started < kits]
        visits: *a_to_l
  - name: B->L
    tool: gripper
    variants:
      # a started kit, else a new one while the order needs one
      - when: [bin_B.level > 0, kit_L.present == 1, kit_L.inspected == 0, kit_L.B < need_B, kit_L.fill > 0]
        visits: &b_to_l
          - {station: bin_B, dwell: grasp, payload: piece, effects: [bin_B.level -= 1]}
          - station: kit_L
            dwell: release
            payload: none
            effects:
              - {when: [kit_L.fill == 0], do: [started += 1]}
              - {do: [kit_L.B += 1, kit_L.fill += 1, placed += 1]}
      - when: [bin_B.level > 0, kit_L.present == 1, kit_L.fill == 0, started < kits]
        visits: *b_to_l
  - name: C->L
    tool: gripper
    variants:
      # a started kit, else a new one while the order needs one
      - when: [bin_C.level > 0, kit_L.present == 1, kit_L.inspected == 0, kit_L.C < need_C, kit_L.fill > 0]
        visits: &c_to_l
          - {station: bin_C, dwell: grasp, payload: piece, effects: [bin_C.level -= 1]}
          - station: kit_L
            dwell: release
            payload: none
            effects:
              - {when: [kit_L.fill == 0], do: [started += 1]}
              - {do: [kit_L.C += 1, kit_L.fill += 1, placed += 1]}
      - when: [bin_C.level > 0, kit_L.present == 1, kit_L.fill == 0, started < kits]
        visits: *c_to_l
  - name: A->R
    tool: gripper
    variants:
      # a started kit, else a new one while the order needs one
      - when: [bin_A.level > 0, kit_R.present == 1, kit_R.inspected == 0, kit_R.A < need_A, kit_R.fill > 0]
        visits: &a_to_r
          - {station: bin_A, dwell: grasp, payload: piece, effects: [bin_A.level -= 1]}
          - station: kit_R
            dwell: release
            payload: none
            effects:
              - {when: [kit_R.fill == 0], do: [started += 1]}
              - {do: [kit_R.A += 1, kit_R.fill += 1, placed += 1]}
      - when: [bin_A.level > 0, kit_R.present == 1, kit_R.fill == 0, started < kits]
        visits: *a_to_r
  - name: B->R
    tool: gripper
    variants:
      # a started kit, else a new one while the order needs one
      - when: [bin_B.level > 0, kit_R.present == 1, kit_R.inspected == 0, kit_R.B < need_B, kit_R.fill > 0]
        visits: &b_to_r
          - {station: bin_B, dwell: grasp, payload: piece, effects: [bin_B.level -= 1]}
          - station: kit_R
            dwell: release
            payload: none
            effects:
              - {when: [kit_R.fill == 0], do: [started += 1]}
              - {do: [kit_R.B += 1, kit_R.fill += 1, placed += 1]}
      - when: [bin_B.level > 0, kit_R.present == 1, kit_R.fill == 0, started < kits]
        visits: *b_to_r
  - name: C->R
    tool: gripper
    variants:
      # a started kit, else a new one while the order needs one
      - when: [bin_C.level > 0, kit_R.present == 1, kit_R.inspected == 0, kit_R.C < need_C, kit_R.fill > 0]
        visits: &c_to_r
          - {station: bin_C, dwell: grasp, payload: piece, effects: [bin_C.level -= 1]}
          - station: kit_R
            dwell: release
            payload: none
            effects:
              - {when: [kit_R.fill == 0], do: [started += 1]}
              - {do: [kit_R.C += 1, kit_R.fill += 1, placed += 1]}
      - when: [bin_C.level > 0, kit_R.present == 1, kit_R.fill == 0, started < kits]
        visits: *c_to_r
  - name: L->out
    tool: gripper
    variants:
      - when: [kit_L.present == 1, kit_L.inspected == 1, shipped < kits]
        visits:
          - {station: kit_L_tray, dwell: grasp, payload: box, effects: [kit_L.present = 0, kit_L.fill = 0, kit_L.A = 0, kit_L.B = 0, kit_L.C = 0, kit_L.inspected = 0]}
          - {station: outbound, dwell: release, payload: none, effects: [shipped += 1]}
  - name: R->out
    tool: gripper
    variants:
      - when: [kit_R.present == 1, kit_R.inspected == 1, shipped < kits]
        visits:
          - {station: kit_R_tray, dwell: grasp, payload: box, effects: [kit_R.present = 0, kit_R.fill = 0, kit_R.A = 0, kit_R.B = 0, kit_R.C = 0, kit_R.inspected = 0]}
          - {station: outbound, dwell: release, payload: none, effects: [shipped += 1]}
  - {name: wait, role: wait}

human:
  start: desk
  idle_task: desk work
  weights:
    - {name: refill, range: [1, 2]}
    - {name: inspect, range: [3, 5]}
    - {name: bring_tray, range: [2, 4]}
    - {name: desk, range: [0.5, 1.5]}
  tasks:
    - name: refill A
      weight: refill
      when: [bin_A.level < bin_capacity]
      deficit: {level: bin_A.level, capacity: bin_capacity, boost: low_bin_boost, below: low_bin_level}
      legs: [{zone: shelf, work: human.pick_s}, {zone: bin_A, work: human.load_s}]
      effects: [bin_A.level = bin_capacity]
    - name: refill B
      weight: refill
      when: [bin_B.level < bin_capacity]
      deficit: {level: bin_B.level, capacity: bin_capacity, boost: low_bin_boost, below: low_bin_level}
      legs: [{zone: shelf, work: human.pick_s}, {zone: bin_B, work: human.load_s}]
      effects: [bin_B.level = bin_capacity]
    - name: refill C
      weight: refill
      when: [bin_C.level < bin_capacity]
      deficit: {level: bin_C.level, capacity: bin_capacity, boost: low_bin_boost, below: low_bin_level}
      legs: [{zone: shelf, work: human.pick_s}, {zone: bin_C, work: human.load_s}]
      effects: [bin_C.level = bin_capacity]
    - name: inspect kit L
      weight: inspect
      when: [kit_L.present == 1, kit_L.inspected == 0, kit_L.fill >= need_A + need_B + need_C]
      legs: [{zone: kit_L, work: [8, 16]}]
      effects: [{when: [kit_L.present == 1, kit_L.fill >= need_A + need_B + need_C], do: [kit_L.inspected = 1]}]
    - name: inspect kit R
      weight: inspect
      when: [kit_R.present == 1, kit_R.inspected == 0, kit_R.fill >= need_A + need_B + need_C]
      legs: [{zone: kit_R, work: [8, 16]}]
      effects: [{when: [kit_R.present == 1, kit_R.fill >= need_A + need_B + need_C], do: [kit_R.inspected = 1]}]
    - name: bring tray L
      weight: bring_tray
      when: [kit_L.present == 0]
      legs: [{zone: tray_stack, work: human.pick_s}, {zone: kit_L, work: human.place_box_s}]
      effects: [{when: [kit_L.present == 0], do: [kit_L.present = 1]}]
    - name: bring tray R
      weight: bring_tray
      when: [kit_R.present == 0]
      legs: [{zone: tray_stack, work: human.pick_s}, {zone: kit_R, work: human.place_box_s}]
      effects: [{when: [kit_R.present == 0], do: [kit_R.present = 1]}]
    - name: desk work
      weight: desk
      legs: [{zone: desk, work: human.desk_s}]

order:
  complete: [shipped >= kits]
  rewards:
    - {key: piece, count: placed, total: kits * (need_A + need_B + need_C)}
    - {key: box, count: shipped, total: kits, progress: true}

observation:
  - {group: line, name: bin_level, values: [bin_A.level, bin_B.level, bin_C.level], range: [0, 8], doc: "parts in bin A, B, C"}
  - {group: line, name: kit_present, values: [kit_L.present, kit_R.present], doc: "a tray is in slot L, R"}
  - {group: line, name: kit_a, values: [kit_L.A / need_A, kit_R.A / need_A], doc: "parts A in the kit in slot L, R (fraction of the kit's)"}
  - {group: line, name: kit_b, values: [kit_L.B / need_B, kit_R.B / need_B], doc: "parts B in the kit in slot L, R (fraction of the kit's)"}
  - {group: line, name: kit_c, values: [kit_L.C / need_C, kit_R.C / need_C], doc: "parts C in the kit in slot L, R (fraction of the kit's)"}
  - {group: line, name: kit_inspected, values: [kit_L.inspected, kit_R.inspected], doc: "the kit in slot L, R is inspected"}
  - {group: process, name: parts_to_place, values: ["(kits * (need_A + need_B + need_C) - placed) / (kits * (need_A + need_B + need_C))"], doc: "parts the order still needs placed (fraction of the order)"}

display:
  - {count: bin_a_p, value: bin_A.level}
  - {count: bin_b_p, value: bin_B.level}
  - {count: bin_c_p, value: bin_C.level}
  - {body: kit_l, shown: kit_L.present}
  - {count: kit_l_a, value: kit_L.A}
  - {count: kit_l_b, value: kit_L.B}
  - {count: kit_l_c, value: kit_L.C}
  - {geom: kit_l_check, shown: kit_L.inspected}
  - {body: kit_r, shown: kit_R.present}
  - {count: kit_r_a, value: kit_R.A}
  - {count: kit_r_b, value: kit_R.B}
  - {count: kit_r_c, value: kit_R.C}
  - {geom: kit_r_check, shown: kit_R.inspected}
  - {count: outbound_k, value: shipped}
