"""The mesh of one visual geometry as the browser draws it.

Pinocchio's meshcat viewer sends a mesh file's text to the browser, where three.js parses
it and merges its parts (the objects and materials of an OBJ file, the nodes and primitives
of a COLLADA file) into one buffer. Two faults follow, both silent:

* the merge needs every part to carry the same vertex attributes; when one part has
  texture coordinates or normals and another has none, it fails and the whole link is not
  drawn (pybullet's Panda lost its forearm, link 7 and part of its hand: its OBJ files mix
  textured and untextured parts);
* three.js's COLLADA loader places some files' parts wrongly: example-robot-data's UR5 was
  drawn with its shoulder, elbow and wrist shells apart from their links, although every
  primitive of those files carries the same attributes.

Formats other than OBJ, STL and COLLADA are not drawn at all. So no mesh file goes to the
browser's parsers: each goes as the triangles assimp reads from it, the loader Pinocchio
uses for collision geometry (:func:`mesh_triangles`), coloured with the URDF's material.
The one thing lost is a COLLADA file's own per-part colours (the browser's route for OBJ
and STL files also draws them in the URDF's colour).

``tests/test_viewer_meshes.py`` checks the drawing by pixels in a real Chromium.
"""

from __future__ import annotations

import coal
import meshcat.geometry as geometry
import numpy as np
from numpy.typing import NDArray


def mesh_triangles(path: str) -> tuple[NDArray[np.float32], NDArray[np.uint32]]:
    """The triangles of a mesh file at unit scale, as assimp reads them: ``(N, 3)`` vertices
    in the mesh's own frame [the file's units] and ``(M, 3)`` faces, indices into them.

    The geometry object's ``meshScale`` is not applied: the viewer scales the placement, as
    it does for the meshes the browser parses.
    """
    bvh = coal.MeshLoader().load(path, np.ones(3))
    vertices = np.asarray(bvh.vertices(), dtype=np.float64).reshape(-1, 3)
    faces = np.array([[bvh.tri_indices(k)[i] for i in range(3)] for k in range(bvh.num_tris)], dtype=np.int64).reshape(
        -1, 3
    )
    return vertices.astype(np.float32), faces.astype(np.uint32)


def browser_mesh(path: str) -> geometry.TriangularMeshGeometry | None:
    """What to send the browser for the mesh file at ``path``: its triangles
    (:func:`mesh_triangles`), or ``None`` when assimp cannot read it or finds no triangle in
    it, so that Pinocchio's own route (the browser's parser) tries."""
    try:
        vertices, faces = mesh_triangles(path)
    except (RuntimeError, ValueError):
        return None
    if faces.shape[0] == 0:
        return None
    return geometry.TriangularMeshGeometry(vertices, faces)
