# A rig to calibrate: 20 random postures in the paper's ranges (the wrist random too), paper rig,
# Kinect v2 noise, each camera really 1 deg (N(0, 1 deg) about a random axis) and 10 mm
# (N(0, 10 mm) per axis) from where cameras.json says. `cylpose render` writes the rig that
# rendered as cameras_true.json; `cylpose calibrate` should recover it from cameras.json:
#   build/cylpose render scenarios/calibrate.yaml --out /tmp/cal
#   build/cylpose calibrate /tmp/cal --out /tmp/cal/cameras_calibrated.json
name: calibrate
seed: 4111
rig: {preset: paper}
calibration_error: {rotation_deg: 1.0, translation_m: 0.01}
postures:
  - random: {count: 20, seed: 4112, min_deg: [-90, -180, -90, -180, -90, 0], max_deg: [90, 0, 90, 180, 90, 0]}
methods: [original, proposed, model_fit]
