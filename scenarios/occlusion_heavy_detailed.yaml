# scenarios/occlusion_heavy.yaml on the detailed UR5 (robots/ur5_detailed/).
include: occlusion_heavy.yaml
name: occlusion_heavy_detailed
robot: ../robots/ur5_detailed/ur5_detailed.urdf
