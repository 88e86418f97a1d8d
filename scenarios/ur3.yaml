# The paper's sweep (scenarios/paper_table1.yaml) on the UR3 (robots/ur3/, from UR's DH table),
# in the paper's rig.
include: paper_table1.yaml
name: ur3
robot: ../robots/ur3/ur3.urdf
