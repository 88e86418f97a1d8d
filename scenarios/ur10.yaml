# The paper's sweep (scenarios/paper_table1.yaml) on the UR10 (robots/ur10/, from UR's DH
# table), in the paper's rig: its cameras were placed for a UR5, so with the UR10's arm upright
# (q2 near -90) its wrist is above their view and model_fit says so.
include: paper_table1.yaml
name: ur10
robot: ../robots/ur10/ur10.urdf
