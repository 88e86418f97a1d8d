# The paper's Table 1 sweep (scenarios/paper_table1.yaml) on the detailed UR5: meshes with the
# housings' fillets and end caps, the tubes' flared collars, the forearm's taper and the flange
# (robots/generate_ur.py), painted as the paper's arm.
include: paper_table1.yaml
name: paper_table1_detailed
robot: ../robots/ur5_detailed/ur5_detailed.urdf
