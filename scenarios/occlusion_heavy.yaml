# Occlusion-heavy: random postures in the paper's ranges while an operator walks back and forth
# between camera 1 and the arm, close to the base, so that link 2 is often hidden from it.
name: occlusion_heavy
seed: 11
rig: {preset: paper}
scene:
  operator:
    height_m: 1.8
    path: [[-0.5, -0.55, 0], [0.4, -0.55, 0], [-0.3, -0.6, 0], [0.5, -0.5, 0], [-0.4, -0.55, 0]]
postures:
  - random: {count: 200, seed: 11, min_deg: [-90, -180, -90, -90, 0, 0], max_deg: [90, 0, 90, -90, 0, 0]}
methods: [original, proposed, model_fit]
