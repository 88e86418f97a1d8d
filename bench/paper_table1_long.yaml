# paper_table1.yaml with its sweeps in half-degree steps: 361 + 361 + 361 = 1,083 postures, for
# measuring evaluate's memory against the number of frames (reports/performance.md):
#   /usr/bin/time -v build/cylpose evaluate bench/paper_table1_long.yaml --frames 100 --out /tmp/a
#   /usr/bin/time -v build/cylpose evaluate bench/paper_table1_long.yaml --frames 1000 --out /tmp/b
include: ../scenarios/paper_table1.yaml
name: paper_table1_long
postures:
  - sweep: {joint: 1, from_deg: -90, to_deg: 90, step_deg: 0.5, rest_deg: [0, -90, 0, -90, 0, 0]}
  - sweep: {joint: 2, from_deg: -180, to_deg: 0, step_deg: 0.5, rest_deg: [0, -90, 0, -90, 0, 0]}
  - sweep: {joint: 3, from_deg: -90, to_deg: 90, step_deg: 0.5, rest_deg: [0, -90, 0, -90, 0, 0]}
