"""Element faces split into triangles for the contact search, each triangle carrying its face.

``triangulate`` makes ``FaceTriangles`` from triangles (n, 3), quads (n, 4) or 9-node faces
(n, 9: corners, mid-edges from corner 0 -> 1 on, centre): two triangles per quad, eight per
9-node face (corner, mid-edge, centre), outward by the right-hand rule, with each triangle's
parent face and its vertices' face coordinates (xi, eta) in [-1, 1]^2, from which the contact
(``contact.py``) evaluates the face's own shape functions at a contact point.
"""
from __future__ import annotations

import numpy as np

_QUAD_UV = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [0.0, -1.0], [1.0, 0.0],
                     [0.0, 1.0], [-1.0, 0.0], [0.0, 0.0]])      # (xi, eta) of the face nodes
_SPLIT = {3: [[0, 1, 2]], 4: [[0, 1, 2], [0, 2, 3]],          # face nodes of each triangle
          9: [[0, 4, 8], [0, 8, 7], [1, 5, 8], [1, 8, 4], [2, 6, 8], [2, 8, 5], [3, 7, 8], [3, 8, 6]]}


class FaceTriangles(np.ndarray):
    """Triangles (n, 3) of node indices that split element faces, carrying the faces: ``faces``
    (n_faces, 3, 4 or 9 nodes), ``face_of`` (n,) the face of each triangle and ``uv`` (n, 3, 2)
    its vertices' face coordinates. Slices and views are plain triangles (``faces`` None)."""

    def __new__(cls, tris, faces=None, face_of=None, uv=None):
        obj = np.ascontiguousarray(tris, dtype=np.int64).view(cls)
        obj.faces, obj.face_of, obj.uv = faces, face_of, uv
        return obj

    def __array_finalize__(self, obj):
        self.faces = self.face_of = self.uv = None

    def __reduce__(self):
        return FaceTriangles, (np.asarray(self), self.faces, self.face_of, self.uv)


def triangulate(faces):
    """``FaceTriangles`` from triangles (n, 3), quads (n, 4) or 9-node faces (n, 9), outward by
    the right-hand rule; returns (triangles, index of the parent face)."""
    faces = np.asarray(faces, dtype=np.int64)
    nn = faces.shape[1] if faces.ndim == 2 else 0
    if nn not in _SPLIT:
        raise ValueError(f"target.faces: expected triangles, quads or 9-node faces, got {nn} nodes per face")
    split = np.array(_SPLIT[nn])
    tris = np.concatenate([faces[:, s] for s in split])
    parent = np.tile(np.arange(len(faces)), len(split))
    ref = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]) if nn == 3 else _QUAD_UV
    uv = np.repeat(ref[split], len(faces), axis=0)
    return FaceTriangles(tris, faces, parent, uv), parent
