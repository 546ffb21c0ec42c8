# Held-out operator profile: lingers at the box slots (slow lid closing and box placing, boxes
# and lids preferred over everything else).
human:
  close_lid_s: {min: 10.0, max: 16.0}
  place_box_s: {min: 6.0, max: 10.0}
  weight_close_lid: {min: 4.0, max: 6.0}
  weight_bring_box: {min: 4.0, max: 6.0}
  weight_desk: {min: 0.2, max: 0.5}
