# About 20 frames for CI: random postures in the paper's ranges and an operator walking past.
name: smoke
seed: 7
rig: {preset: paper}
scene:
  operator: {height_m: 1.75, path: [[-0.9, -0.8, 0], [0.9, -0.8, 0]]}
postures:
  - random: {count: 20, seed: 7, min_deg: [-90, -180, -90, -90, 0, 0], max_deg: [90, 0, 90, -90, 0, 0]}
methods: [original, proposed]
gates:
  - {name: proposed q1 accuracy, method: proposed, metric: q1.mae_deg, op: "<=", threshold: 2.0}
  - {name: proposed q2 accuracy, method: proposed, metric: q2.mae_deg, op: "<=", threshold: 2.0}
  - {name: proposed q3 accuracy, method: proposed, metric: q3.mae_deg, op: "<=", threshold: 2.0}
  # Speed: a floor a loaded CI machine still clears (this machine: about 9 frames/s).
  - {name: proposed speed floor, method: proposed, metric: frames_per_second, op: ">=", threshold: 0.5}
