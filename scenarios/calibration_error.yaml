# paper_table1 with a miscalibrated rig: each camera really sits rotated by N(0, 1 deg) and
# shifted by N(0, 10 mm) per axis from where the calibration says.
include: paper_table1.yaml
name: calibration_error
calibration_error: {rotation_deg: 1.0, translation_m: 0.01}
