#!/usr/bin/env python3
"""Writes the detailed Universal Robots descriptions: robots/<name>/<name>.urdf and its meshes.

    robots/generate_ur.py            # all of them: ur5_detailed, ur10, ur3
    robots/generate_ur.py ur10       # one

Kinematics: UR's published DH tables (CB3), the same frames and zeroes as robots/ur5/ur5.urdf
(standard DH: T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i), alpha = (pi/2, 0, 0, pi/2, -pi/2, 0)), and
the offsets along the joint-2 axis of ur_description (shoulder, elbow; wrist 1 = d4).

Shapes: every part a closed surface of revolution (a lathe of a profile) in a mesh of its own, so
that each mesh is one closed shell: joint housings with rounded (filleted) ends and end caps, the
tubes with the flared collars where they meet the housings, the forearm's taper, the tool flange.
Sizes are read off UR's data-sheet outline drawings (UR5: base 149 mm across, shoulder and elbow
housings 120 mm, wrists 90 mm; UR10: base 190 mm, shoulder 150 mm; UR3: base 128 mm, wrists 63 mm);
they are approximate to a few millimetres, the kinematics exact.

Paint as in the paper's arm (Shi et al. 2019): the shoulder-lift housing's wall blue (paper link
2, its lid grey), the upper-arm tube red (3) and the forearm tube green (5), collars included:
the paint is on the mesh's materials (paper_link_<N>_paint), the rest of a part takes the URDF
visual's material.
"""

import math
import os
import sys

SEGMENTS = 64  # around: chord error r (1 - cos(pi / 64)) = 0.09 mm at r = 0.075 m

ROBOTS = {
    # name: DH (d1, a2, a3, d4, d5, d6), joint-2-axis offsets, radii, collar length, fillet (m)
    "ur5_detailed": dict(
        robot="ur5", d1=0.089159, a2=-0.425, a3=-0.39225, d4=0.10915, d5=0.09465, d6=0.0823,
        shoulder_offset=0.13585, elbow_offset=-0.1197,
        r_base=0.0745, r_pan=0.060, r_shoulder=0.060, r_upper=0.0545, r_elbow=0.060,
        r_fore=(0.047, 0.038), r_wrist=0.045, r_wrist3=0.039, r_flange=0.0315,
        collar=0.040, fillet=0.008, effort=(150, 150, 150, 28, 28, 28)),
    "ur10": dict(
        robot="ur10", d1=0.1273, a2=-0.612, a3=-0.5723, d4=0.163941, d5=0.1157, d6=0.0922,
        shoulder_offset=0.220941, elbow_offset=-0.1719,
        r_base=0.095, r_pan=0.075, r_shoulder=0.075, r_upper=0.0625, r_elbow=0.060,
        r_fore=(0.050, 0.043), r_wrist=0.045, r_wrist3=0.045, r_flange=0.0315,
        collar=0.050, fillet=0.010, effort=(330, 330, 150, 54, 54, 54)),
    "ur3": dict(
        robot="ur3", d1=0.1519, a2=-0.24365, a3=-0.21325, d4=0.11235, d5=0.08535, d6=0.0819,
        shoulder_offset=0.1198, elbow_offset=-0.0925,
        r_base=0.064, r_pan=0.045, r_shoulder=0.045, r_upper=0.0375, r_elbow=0.045,
        r_fore=(0.035, 0.032), r_wrist=0.032, r_wrist3=0.032, r_flange=0.0315,
        collar=0.030, fillet=0.006, effort=(56, 56, 28, 12, 12, 12)),
}

MATERIALS = {  # name: rgb; the paint's names carry their paper link
    "grey": (0.62, 0.62, 0.64),
    "black": (0.05, 0.05, 0.05),
    "paper_link_2_paint": (0.10, 0.22, 0.80),
    "paper_link_3_paint": (0.80, 0.10, 0.10),
    "paper_link_5_paint": (0.12, 0.65, 0.20),
}


def lathe(profile, start_cap, end_cap):
    """A closed surface of revolution about z: profile = [(z, r, material)], the material that of
    the band from a point to the next. Returns (vertices, [(material, [faces])])."""
    vertices, groups = [], []

    def group(material):
        if not groups or groups[-1][0] != material:
            groups.append((material, []))
        return groups[-1][1]

    rings = []
    for z, r, _ in profile:
        ring = len(vertices)
        for i in range(SEGMENTS):
            a = 2 * math.pi * i / SEGMENTS
            vertices.append((r * math.cos(a), r * math.sin(a), z))
        rings.append(ring)
    for b in range(len(profile) - 1):
        faces = group(profile[b][2])
        r0, r1 = rings[b], rings[b + 1]
        for i in range(SEGMENTS):
            j = (i + 1) % SEGMENTS
            faces.append((r0 + i, r0 + j, r1 + j))
            faces.append((r0 + i, r1 + j, r1 + i))
    for ring, (z, _, _), material, outward in ((rings[0], profile[0], start_cap, -1),
                                               (rings[-1], profile[-1], end_cap, 1)):
        centre = len(vertices)
        vertices.append((0.0, 0.0, z))
        faces = group(material)
        for i in range(SEGMENTS):
            j = (i + 1) % SEGMENTS
            faces.append((centre, ring + i, ring + j) if outward > 0 else (centre, ring + j, ring + i))
    return vertices, groups


def write_obj(path, vertices, groups):
    with open(path, "w") as f:
        f.write("# written by robots/generate_ur.py\nmtllib materials.mtl\n")
        for x, y, z in vertices:
            f.write(f"v {x:.5f} {y:.5f} {z:.5f}\n")
        for material, faces in groups:
            f.write(f"usemtl {material}\n")
            for a, b, c in faces:
                f.write(f"f {a + 1} {b + 1} {c + 1}\n")


def housing(z0, z1, r, f, material, round_start=True, round_end=True, lid=None):
    """A joint housing from z0 to z1 of radius r, its ends rounded by quarter circles of radius
    f, as [(z, r, material)]; the rounded edges in `lid` (the wall's material if None)."""
    lid = lid or material
    p = []
    if round_start:
        for k in range(7):
            a = math.pi / 2 * k / 6
            p.append((z0 + f - f * math.cos(a), r - f + f * math.sin(a), lid if k < 6 else material))
    else:
        p.append((z0, r, material))
    p.append((z1 - f if round_end else z1, r, lid))
    if round_end:
        for k in range(1, 7):
            a = math.pi / 2 * k / 6
            p.append((z1 - f + f * math.sin(a), r - f + f * math.cos(a), lid))
    return p


def tube(z0, z1, r0, r1, flare, length, material):
    """A tube from z0 to z1 tapering r0 -> r1, flared by `flare` over `length` at both ends (a
    cosine collar) where it meets the housings, as [(z, r, material)]."""
    p = []
    for k in range(9):
        p.append((z0 + length * k / 8, r0 + flare * (1 + math.cos(math.pi * k / 8)) / 2, material))
    for k in range(9):
        p.append((z1 - length + length * k / 8,
                  r1 + flare * (1 - math.cos(math.pi * k / 8)) / 2, material))
    return p


def write_robot(name, s, root):
    folder = os.path.join(root, name)
    meshes = os.path.join(folder, "meshes")
    os.makedirs(meshes, exist_ok=True)
    with open(os.path.join(meshes, "materials.mtl"), "w") as f:
        f.write("# written by robots/generate_ur.py\n")
        for m, (r, g, b) in MATERIALS.items():
            f.write(f"newmtl {m}\nKd {r:.2f} {g:.2f} {b:.2f}\nKa 0 0 0\nKs 0 0 0\nd 1\n\n")
    d1, a2, a3, d4, d5, d6 = (s[k] for k in ("d1", "a2", "a3", "d4", "d5", "d6"))
    o_s = s["shoulder_offset"]
    o_e = o_s + s["elbow_offset"]
    f = s["fillet"]
    r_w = s["r_wrist"]
    r_fore0, r_fore1 = s["r_fore"]
    top = o_s + 1.25 * s["r_upper"] + 0.006  # the housings' outer ends: past the collars
    flare = 0.25 * s["r_upper"]
    parts = {  # mesh name: (profile, start cap material, end cap material)
        "base": (housing(0.0, 0.032, s["r_base"], 0.004, "grey", round_start=False), "grey", "grey"),
        "pan_housing": (housing(0.032, d1 + s["r_shoulder"], s["r_pan"], f, "grey",
                                round_start=False), "grey", "grey"),
        "shoulder_housing": (housing(0.0, top, s["r_shoulder"], f, "paper_link_2_paint",
                                     round_start=False, lid="grey"), "grey", "grey"),
        "upper_arm_tube": (tube(0.7 * s["r_shoulder"], -a2 - 0.7 * s["r_elbow"], s["r_upper"],
                                s["r_upper"], flare, s["collar"], "paper_link_3_paint"),
                           "paper_link_3_paint", "paper_link_3_paint"),
        "elbow_housing": (housing(o_e - r_fore0 - 0.01, top, s["r_elbow"], f, "grey"),
                          "grey", "grey"),
        "forearm_tube": (tube(0.7 * s["r_elbow"], -a3 - 0.7 * r_w, r_fore0, r_fore1,
                              0.25 * r_fore0, s["collar"], "paper_link_5_paint"),
                         "paper_link_5_paint", "paper_link_5_paint"),
        "wrist_1_housing": (housing(o_e - r_w, d4, r_w, f, "black", round_end=False),
                            "black", "black"),
        "wrist_2_housing": (housing(-r_w, d5, r_w, f, "black", round_end=False), "black", "black"),
        "wrist_3_housing": (housing(-r_w, d6 - 0.006, s["r_wrist3"], f, "black",
                                    round_end=False), "black", "black"),
        "flange": (housing(d6 - 0.006, d6, s["r_flange"], 0.001, "grey", round_start=False),
                   "grey", "grey"),
    }
    for part, (profile, cap0, cap1) in parts.items():
        vertices, groups = lathe(profile, cap0, cap1)
        write_obj(os.path.join(meshes, part + ".obj"), vertices, groups)

    half_pi = math.pi / 2
    effort = s["effort"]

    def visual(vname, mesh, xyz, rpy, material):
        return (f'    <visual name="{vname}">\n'
                f'      <origin xyz="{xyz[0]:.6g} {xyz[1]:.6g} {xyz[2]:.6g}" '
                f'rpy="{rpy[0]:.17g} {rpy[1]:.17g} {rpy[2]:.17g}"/>\n'
                f'      <geometry><mesh filename="meshes/{mesh}.obj"/></geometry>\n'
                f'      <material name="{material}"/>\n    </visual>\n')

    def joint(jname, parent, child, xyz, rpy, k):
        return (f'  <joint name="{jname}" type="revolute">\n'
                f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
                f'    <origin xyz="{xyz[0]:.6g} {xyz[1]:.6g} {xyz[2]:.6g}" '
                f'rpy="{rpy[0]:.17g} {rpy[1]:.17g} {rpy[2]:.17g}"/>\n'
                f'    <axis xyz="0 0 1"/>\n'
                f'    <limit lower="-6.283185307179586" upper="6.283185307179586" '
                f'effort="{effort[k]}" velocity="3.15"/>\n  </joint>\n')

    along_minus_y = (half_pi, 0, 0)   # a lathe's z along -y of the link
    along_minus_x = (0, -half_pi, 0)  # along -x
    pedestal_h = 0.7
    urdf = [f'<?xml version="1.0"?>\n<!-- Written by robots/generate_ur.py: do not edit, rerun it.\n'
            f'  {s["robot"].upper()} (CB3), DH d1 {d1}, a2 {a2}, a3 {a3}, d4 {d4}, d5 {d5}, d6 {d6};\n'
            f'  offsets along the joint-2 axis: shoulder {o_s}, elbow {s["elbow_offset"]}.\n'
            f'  Frames and zeroes as robots/ur5/ur5.urdf. Meshes: closed lathes, one per part. -->\n'
            f'<robot name="{name}">\n']
    for m, (r, g, b) in MATERIALS.items():
        if not m.startswith("paper_link"):
            urdf.append(f'  <material name="{m}"><color rgba="{r} {g} {b} 1"/></material>\n')
    urdf.append('  <material name="pedestal"><color rgba="0.40 0.36 0.30 1"/></material>\n\n')
    urdf.append('  <link name="base_link">\n' +
                visual("paper_link_1_base", "base", (0, 0, 0), (0, 0, 0), "grey") + '  </link>\n')
    urdf.append(f'  <joint name="pedestal_joint" type="fixed">\n    <parent link="base_link"/>\n'
                f'    <child link="pedestal"/>\n    <origin xyz="0 0 {-pedestal_h / 2}" rpy="0 0 0"/>\n'
                f'  </joint>\n  <link name="pedestal">\n    <visual name="pedestal">\n'
                f'      <geometry><box size="0.30 0.30 {pedestal_h}"/></geometry>\n'
                f'      <material name="pedestal"/>\n    </visual>\n  </link>\n\n')
    urdf.append(joint("shoulder_pan_joint", "base_link", "shoulder_link", (0, 0, 0), (0, 0, 0), 0))
    urdf.append('  <link name="shoulder_link">\n' +
                visual("paper_link_1_pan_housing", "pan_housing", (0, 0, 0), (0, 0, 0), "grey") +
                visual("paper_link_1_shoulder_lift_housing", "shoulder_housing", (0, 0, d1), along_minus_y,
                       "grey") + '  </link>\n')
    urdf.append(joint("shoulder_lift_joint", "shoulder_link", "upper_arm_link", (0, 0, d1),
                      (half_pi, 0, 0), 1))
    urdf.append('  <link name="upper_arm_link">\n' +
                visual("paper_link_3_upper_arm_tube", "upper_arm_tube", (0, 0, o_s), along_minus_x, "grey") +
                visual("paper_link_4_elbow_housing", "elbow_housing", (a2, 0, 0), (0, 0, 0),
                       "grey") + '  </link>\n')
    urdf.append(joint("elbow_joint", "upper_arm_link", "forearm_link", (a2, 0, 0), (0, 0, 0), 2))
    urdf.append('  <link name="forearm_link">\n' +
                visual("paper_link_5_forearm_tube", "forearm_tube", (0, 0, o_e), along_minus_x, "grey") +
                '  </link>\n')
    urdf.append(joint("wrist_1_joint", "forearm_link", "wrist_1_link", (a3, 0, 0), (0, 0, 0), 3))
    urdf.append('  <link name="wrist_1_link">\n' +
                visual("paper_link_6_wrist_1_housing", "wrist_1_housing", (0, 0, 0), (0, 0, 0),
                       "black") + '  </link>\n')
    urdf.append(joint("wrist_2_joint", "wrist_1_link", "wrist_2_link", (0, 0, d4),
                      (half_pi, 0, 0), 4))
    urdf.append('  <link name="wrist_2_link">\n' +
                visual("paper_link_7_wrist_2_housing", "wrist_2_housing", (0, 0, 0), (0, 0, 0),
                       "black") + '  </link>\n')
    urdf.append(joint("wrist_3_joint", "wrist_2_link", "wrist_3_link", (0, 0, d5),
                      (-half_pi, 0, 0), 5))
    urdf.append('  <link name="wrist_3_link">\n' +
                visual("paper_link_8_wrist_3_housing", "wrist_3_housing", (0, 0, 0), (0, 0, 0),
                       "black") +
                visual("paper_link_8_flange", "flange", (0, 0, 0), (0, 0, 0), "grey") +
                '  </link>\n')
    urdf.append(f'  <joint name="flange_joint" type="fixed">\n    <parent link="wrist_3_link"/>\n'
                f'    <child link="flange"/>\n    <origin xyz="0 0 {d6}" rpy="0 0 0"/>\n'
                f'  </joint>\n  <link name="flange"/>\n</robot>\n')
    with open(os.path.join(folder, name + ".urdf"), "w") as out:
        out.write("".join(urdf))


def main():
    root = os.path.dirname(os.path.abspath(__file__))
    names = sys.argv[1:] or list(ROBOTS)
    for name in names:
        if name not in ROBOTS:
            sys.exit(f"generate_ur.py: unknown robot '{name}' (one of {', '.join(ROBOTS)})")
        write_robot(name, ROBOTS[name], root)


if __name__ == "__main__":
    main()
