# About 20 frames for CI: random postures in the paper's ranges and an operator walking past.
name: smoke
seed: 7
rig: {preset: paper}
scene:
  operator: {height_m: 1.75, path: [[-0.9, -0.8, 0], [0.9, -0.8, 0]]}
postures:
  - random: {count: 20, seed: 7, min_deg: [-90, -180, -90, -90, 0, 0], max_deg: [90, 0, 90, -90, 0, 0]}
methods: [original, proposed, model_fit]
gates:
  - {name: proposed q1 accuracy, method: proposed, metric: q1.mae_deg, op: "<=", threshold: 2.0}
  - {name: proposed q2 accuracy, method: proposed, metric: q2.mae_deg, op: "<=", threshold: 2.0}
  - {name: proposed q3 accuracy, method: proposed, metric: q3.mae_deg, op: "<=", threshold: 2.0}
  # Speed: a floor a loaded CI machine still clears (this machine: about 9 frames/s).
  - {name: proposed speed floor, method: proposed, metric: frames_per_second, op: ">=", threshold: 0.5}
  # model_fit: its q1-q3 MAE on paper_table1 is 0.02-0.04 deg; 0.5 leaves room for the operator
  # and 20 frames, and a joint it reports off by more than 5 degrees is a failure in itself.
  - {name: model_fit q1-q3 accuracy, method: model_fit, metric: all.mae_deg, op: "<=", threshold: 0.5}
  - {name: model_fit no gross errors, method: model_fit, metric: all.over_5_deg, op: "<=", threshold: 0}
  - {name: model_fit wrist gross errors, method: model_fit, metric: wrist.over_5_deg, op: "<=", threshold: 0}
