"""Reading a canonical recording (meta.json + mesh.csv, as `clothmpc import` writes it) for the
Python tools: the frame times and the four corners, with the checks of the C++ reader that a
tool's answer depends on (one line per bad input, docs/recordings.md)."""
import json
import os

import numpy as np


class BadInput(Exception):
    pass


def recording_folders(path):
    if os.path.isfile(os.path.join(path, "meta.json")):
        return [path]
    if not os.path.isdir(path):
        raise BadInput("%s: no such recording or folder" % path)
    found = sorted(os.path.join(path, d) for d in os.listdir(path)
                   if os.path.isfile(os.path.join(path, d, "meta.json")))
    if not found:
        raise BadInput("%s: no canonical recording in it (meta.json + mesh.csv; clothmpc import writes them)" % path)
    return found


def load(folder):
    """Times, lower corners and upper corners (T x 6: xL yL zL xR yR zR), world frame."""
    t, P, cols = load_mesh(folder)
    n = P.shape[2]
    # Canonical order: row 0 is the lower edge, the last row holds the grasped corners.
    corners = lambda a, b: np.concatenate([P[:, :, a], P[:, :, b]], axis=1)
    return t, corners(0, cols - 1), corners(n - cols, n - 1)


def sub_mesh(folder, size):
    """Times and a size x size sub-mesh (T x size x size x 3, world frame; row 0 the lower edge),
    the nodes nearest to evenly spaced rows and columns of the recorded mesh, corners included."""
    t, P, cols = load_mesh(folder)
    rows = P.shape[2] // cols
    ri = [int(round(k * (rows - 1) / float(size - 1))) for k in range(size)]
    ci = [int(round(k * (cols - 1) / float(size - 1))) for k in range(size)]
    grid = P.transpose(0, 2, 1).reshape(len(t), rows, cols, 3)
    return t, grid[:, ri][:, :, ci]


def load_mesh(folder):
    """Times, every node (T x 3 x N: x, y, z rows of the nodes in canonical order) and n_cols."""
    meta_path, mesh_path = os.path.join(folder, "meta.json"), os.path.join(folder, "mesh.csv")
    try:
        with open(meta_path) as f:
            meta = json.load(f)
        rows, cols = int(meta["n_rows"]), int(meta["n_cols"])
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise BadInput("%s: %s" % (meta_path, e))
    try:
        data = np.loadtxt(mesh_path, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError) as e:
        raise BadInput("%s: %s" % (mesh_path, e))
    n = rows * cols
    if data.shape[1] != 1 + 3 * n:
        raise BadInput("%s: %d columns; a %dx%d mesh needs %d (t_s, x0.., y0.., z0..)" %
                       (mesh_path, data.shape[1], rows, cols, 1 + 3 * n))
    t = data[:, 0]
    back = np.nonzero(np.diff(t) <= 0)[0]
    if len(back):
        raise BadInput("%s:%d: t_s = %.6g after %.6g; frame times must increase" %
                       (mesh_path, back[0] + 3, t[back[0] + 1], t[back[0]]))
    if not np.all(np.isfinite(data)):
        raise BadInput("%s: a non-finite value; import the recording with clothmpc import (NaN fill)" % mesh_path)
    return t, data[:, 1:].reshape(len(t), 3, n), cols


def edge_whole(up, min_edge_m):
    """Per frame (up: T x 6 from load): the grasped edge is at least min_edge_m long (0: every
    frame). The grasp holds it at a fixed width, so a narrower frame is a cloth seen edge-on
    (docs/horizon.md, "Frames the camera got wrong")."""
    return np.linalg.norm(up[:, 3:6] - up[:, 0:3], axis=1) >= min_edge_m
