# scenarios/smoke.yaml's 20 frames on the detailed UR5 (robots/ur5_detailed/), for CI: the
# estimators on meshes, collars and tapers. Gates at about twice what each method measures here
# (`cylpose evaluate scenarios/smoke_detailed.yaml`, 2026-12-16; see the end of this file).
include: smoke.yaml
name: smoke_detailed
robot: ../robots/ur5_detailed/ur5_detailed.urdf
# Measured: proposed q1-q3 MAE 0.319 / 0.233 / 0.411 deg; original all-joint MAE 4.205 deg (a
# 178 deg flip included); model_fit q1-q3 MAE 0.030 deg, wrist q4 / q5 measured in 7 / 5 of 20
# frames; every method answers for all 60 of q1-q3.
gates:
  - {name: proposed q1 accuracy, method: proposed, metric: q1.mae_deg, op: "<=", threshold: 0.65}
  - {name: proposed q2 accuracy, method: proposed, metric: q2.mae_deg, op: "<=", threshold: 0.5}
  - {name: proposed q3 accuracy, method: proposed, metric: q3.mae_deg, op: "<=", threshold: 0.8}
  - {name: proposed coverage, method: proposed, metric: all.unmeasurable, op: "<=", threshold: 2}
  - {name: original accuracy, method: original, metric: all.mae_deg, op: "<=", threshold: 8.5}
  - {name: original coverage, method: original, metric: all.unmeasurable, op: "<=", threshold: 2}
  - {name: model_fit q1-q3 accuracy, method: model_fit, metric: all.mae_deg, op: "<=", threshold: 0.06}
  - {name: model_fit coverage, method: model_fit, metric: all.unmeasurable, op: "<=", threshold: 2}
  - {name: model_fit no gross errors, method: model_fit, metric: all.over_5_deg, op: "<=", threshold: 0}
  - {name: model_fit wrist gross errors, method: model_fit, metric: wrist.over_5_deg, op: "<=", threshold: 0}
  - {name: model_fit wrist coverage, method: model_fit, metric: wrist.measured, op: ">=", threshold: 6}
