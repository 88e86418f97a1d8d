# A speed gate that holds on a shared CI machine: proposed's fast stages timed against PCL's
# stock stages (the paper's way) on the same 20 smoke frames in the same run, frame by frame on
# the same worker, so that a machine slowing down slows both. The gate is their ratio of median
# ms per frame, not a frames/s floor. BM_Estimate measures the ratio at 25.9x on paper-rig frames
# (bench/README.md); 5x fails a change that loses four fifths of the lead and no machine's load.
include: smoke.yaml
name: smoke_speed
methods: [proposed, proposed/pcl_reference]
gates:
  - {name: proposed speedup, method: proposed, metric: speedup, speedup_vs: proposed/pcl_reference,
     op: ">=", threshold: 5}
  - {name: proposed q1-q3 accuracy, method: proposed, metric: all.mae_deg, op: "<=", threshold: 0.6}
