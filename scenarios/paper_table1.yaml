# The paper's Table 1 (reconstructed from its figures 13-15): one joint sweeps a semicircle in
# 1-degree steps while the others rest; 181 + 181 + 181 = 543 postures. Paper rig, Kinect v2
# noise, no operator.
name: paper_table1
seed: 20190301
rig:
  preset: paper
  sensor: kinect_v2
postures:
  - sweep: {joint: 1, from_deg: -90, to_deg: 90, step_deg: 1, rest_deg: [0, -90, 0, -90, 0, 0]}
  - sweep: {joint: 2, from_deg: -180, to_deg: 0, step_deg: 1, rest_deg: [0, -90, 0, -90, 0, 0]}
  - sweep: {joint: 3, from_deg: -90, to_deg: 90, step_deg: 1, rest_deg: [0, -90, 0, -90, 0, 0]}
methods: [original, proposed, model_fit]
