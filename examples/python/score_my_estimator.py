"""Score a posture estimator written in Python with cylpose's harness.

    PYTHONPATH=build/python python3 examples/python/score_my_estimator.py OUT_DIR

The estimator: links 3 (red) and 5 (green) by colour, each link's axis by PCA of its points in
the base frame, the joint-2 axis z1 as their cross product, and the angles from the axes as in
the paper (DESIGN.md section 3). A straight arm (q3 near 0) gives no z1: unmeasurable (None).
"""
import os
import sys

import cylpose  # first: it finds the numpy it was built with if this python3 has none
import numpy as np

SCENARIO = os.path.join(os.path.dirname(__file__), "..", "..", "scenarios", "smoke.yaml")


def colour_points(observation, channel):
    """The points of every view whose colour is dominated by `channel` (0 red, 1 green), in B."""
    out = []
    for view in observation["views"]:
        rgb = view["rgb"].astype(np.int32)
        p = view["points"]
        others = [c for c in range(3) if c != channel]
        mask = (rgb[..., channel] > 60) & np.all(rgb[..., channel][..., None] > 2 * rgb[..., others], axis=-1)
        mask &= np.isfinite(p[..., 2])
        X = view["X_BC"]
        out.append(p[mask] @ X[:3, :3].T + X[:3, 3])
    return np.concatenate(out) if out else np.zeros((0, 3))


def axis(points):
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    return centre, vt[0]


def estimate(observation):
    red, green = colour_points(observation, 0), colour_points(observation, 1)
    if len(red) < 50 or len(green) < 50:
        return None  # cannot tell: all three unmeasurable
    c3, d3 = axis(red)
    c5, d5 = axis(green)
    if np.dot(d3, c5 - c3) < 0:  # shoulder -> elbow: towards link 5
        d3 = -d3
    if np.dot(d5, c5 - c3) < 0:  # elbow -> wrist: away from link 3
        d5 = -d5
    z1 = np.cross(d3, d5)
    if np.linalg.norm(z1) < np.sin(np.radians(5)):
        return None  # a straight arm: no plane, no z1
    z1[2] = 0.0  # the joint-2 axis is horizontal
    z1 /= np.linalg.norm(z1)
    if np.dot(z1, [c3[0], c3[1], 0.0]) < 0:  # away from the base's axis, towards link 3
        z1 = -z1
    e_out = np.cross(z1, [0.0, 0.0, 1.0])
    q1 = np.degrees(np.arctan2(z1[0], -z1[1]))
    q2 = np.degrees(np.arctan2(np.dot(np.cross(e_out, d3), z1), np.dot(e_out, d3)))
    q3 = np.degrees(np.arctan2(np.dot(np.cross(d3, d5), z1), np.dot(d3, d5)))
    return [q1, q2, q3]


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "pca_axes_evaluation"
    summary = cylpose.evaluate(SCENARIO, out=out, estimator=estimate, name="pca_axes", frames=10)
    s = summary["methods"]["pca_axes"]["all"]
    print(f"pca_axes: q1-q3 MAE {s['mae_deg']:.3f} deg, {s['unmeasurable']} unmeasurable; "
          f"files in {out}/")
