# Occlusion on demand: 1,000 random postures in the paper's ranges, each with occluders drawn
# until one painted link is hidden by a set share: links 2, 3 and 5, each in five bands of the
# share of its otherwise visible pixels the occluders hide (0-20, 20-40, 40-60, 60-80, 80-95 %),
# frame f taking target f mod 15. Boxes, cylinders, people, tables with objects and reaching
# arms; a third of the occluders (shirts, table objects) wear the robot's paint colours.
# Bands on visible_fraction instead would be out of reach for link 2: half inside link 1's
# housing, it shows at most about half of itself with nothing in the way. A posture that cannot
# meet its target (the link out of view, or hidden by the arm itself) takes the next one it can
# meet (occlusion.json counts them).
name: occlusion_sweep
seed: 20
rig: {preset: paper}
postures:
  - random: {count: 1000, seed: 20, min_deg: [-90, -180, -90, -90, 0, 0], max_deg: [90, 0, 90, -90, 0, 0]}
occlusion:
  - {link: 2, occluded_fraction: [0.0, 0.2], confusers: 0.33, seed: 201, unreachable: next}
  - {link: 2, occluded_fraction: [0.2, 0.4], confusers: 0.33, seed: 202, unreachable: next}
  - {link: 2, occluded_fraction: [0.4, 0.6], confusers: 0.33, seed: 203, unreachable: next}
  - {link: 2, occluded_fraction: [0.6, 0.8], confusers: 0.33, seed: 204, unreachable: next}
  - {link: 2, occluded_fraction: [0.8, 0.95], confusers: 0.33, seed: 205, unreachable: next}
  - {link: 3, occluded_fraction: [0.0, 0.2], confusers: 0.33, seed: 301, unreachable: next}
  - {link: 3, occluded_fraction: [0.2, 0.4], confusers: 0.33, seed: 302, unreachable: next}
  - {link: 3, occluded_fraction: [0.4, 0.6], confusers: 0.33, seed: 303, unreachable: next}
  - {link: 3, occluded_fraction: [0.6, 0.8], confusers: 0.33, seed: 304, unreachable: next}
  - {link: 3, occluded_fraction: [0.8, 0.95], confusers: 0.33, seed: 305, unreachable: next}
  - {link: 5, occluded_fraction: [0.0, 0.2], confusers: 0.33, seed: 501, unreachable: next}
  - {link: 5, occluded_fraction: [0.2, 0.4], confusers: 0.33, seed: 502, unreachable: next}
  - {link: 5, occluded_fraction: [0.4, 0.6], confusers: 0.33, seed: 503, unreachable: next}
  - {link: 5, occluded_fraction: [0.6, 0.8], confusers: 0.33, seed: 504, unreachable: next}
  - {link: 5, occluded_fraction: [0.8, 0.95], confusers: 0.33, seed: 505, unreachable: next}
methods: [original, proposed, model_fit]
