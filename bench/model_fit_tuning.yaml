# model_fit's settings are chosen on this set, not on the reported ones (paper_table1,
# occlusion_heavy): random postures in the paper's ranges with the wrist anywhere, an operator
# walking near the base as in occlusion_heavy, other seeds.
#   build/cylpose evaluate bench/model_fit_tuning.yaml --out /tmp/tuning --threads 2
name: model_fit_tuning
seed: 77
rig: {preset: paper}
scene:
  operator:
    height_m: 1.7
    path: [[0.5, -0.6, 0], [-0.4, -0.5, 0], [0.3, -0.65, 0], [-0.5, -0.55, 0]]
postures:
  - random: {count: 150, seed: 78, min_deg: [-90, -180, -90, -180, -90, -180], max_deg: [90, 0, 90, 180, 90, 180]}
methods: [proposed, model_fit]
