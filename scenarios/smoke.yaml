# About 20 frames for CI: random postures in the paper's ranges and an operator walking past.
name: smoke
seed: 7
rig: {preset: paper}
scene:
  operator: {height_m: 1.75, path: [[-0.9, -0.8, 0], [0.9, -0.8, 0]]}
postures:
  - random: {count: 20, seed: 7, min_deg: [-90, -180, -90, -90, 0, 0], max_deg: [90, 0, 90, -90, 0, 0]}
methods: [original, proposed, model_fit]
# Gates at about twice what each method measures here (20 frames, seed 7; `cylpose evaluate
# scenarios/smoke.yaml`, 2026-12-16): a regression of that size fails CI. Measured: proposed q1-q3
# MAE 0.50 / 0.15 / 0.16 deg; original all-joint MAE 3.83 deg (its 180 deg flips included);
# model_fit q1-q3 MAE 0.023 deg, wrist measured in 10 of 20 frames; every method answers for
# all 60 of q1-q3. The coverage gates (counts of unmeasurable joints, so that they hold on
# the first N frames too) keep a method from passing by giving up.
# Speed is not gated here: an absolute frames/s floor on a shared machine either cannot fail or
# fails at random; bench/ measures it (reports/performance.md).
gates:
  - {name: proposed q1 accuracy, method: proposed, metric: q1.mae_deg, op: "<=", threshold: 1.0}
  - {name: proposed q2 accuracy, method: proposed, metric: q2.mae_deg, op: "<=", threshold: 0.3}
  - {name: proposed q3 accuracy, method: proposed, metric: q3.mae_deg, op: "<=", threshold: 0.35}
  - {name: proposed coverage, method: proposed, metric: all.unmeasurable, op: "<=", threshold: 2}
  - {name: original accuracy, method: original, metric: all.mae_deg, op: "<=", threshold: 8}
  - {name: original coverage, method: original, metric: all.unmeasurable, op: "<=", threshold: 2}
  - {name: model_fit q1-q3 accuracy, method: model_fit, metric: all.mae_deg, op: "<=", threshold: 0.05}
  - {name: model_fit coverage, method: model_fit, metric: all.unmeasurable, op: "<=", threshold: 2}
  # A joint reported off by more than 5 degrees is a failure in itself.
  - {name: model_fit no gross errors, method: model_fit, metric: all.over_5_deg, op: "<=", threshold: 0}
  - {name: model_fit wrist gross errors, method: model_fit, metric: wrist.over_5_deg, op: "<=", threshold: 0}
