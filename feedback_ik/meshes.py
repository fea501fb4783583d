"""The mesh of one visual geometry as the browser draws it.

Pinocchio's meshcat viewer sends a mesh file's text to the browser, where three.js parses
it and merges its parts (the objects and materials of an OBJ file, the primitives of a
COLLADA file) into one buffer. That merge needs every part to carry the same vertex
attributes: when one part has texture coordinates or normals and another has none, it
fails and the whole link is not drawn. pybullet's Panda is an example: ``link5.obj`` and
``hand.obj`` mix textured and untextured parts, so the exported scene lost those links.
Formats other than OBJ, STL and COLLADA are not drawn at all.

This module avoids the browser's parsers where they can fail:

* a COLLADA file whose parts all carry the same attributes goes to the browser as it is,
  since only that route keeps its own materials (:func:`collada_parts_agree` reads the
  file's ``<input>`` lists, the attributes three.js builds);
* any other mesh file goes as the triangles assimp reads from it, the loader Pinocchio
  uses for collision geometry (:func:`mesh_triangles`), coloured with the URDF's material.
  The browser's route for OBJ and STL files keeps no more than that: it too draws them in
  the URDF's colour.

Each triangle gets its own three vertices, so the browser's computed normals are the face
normals: a coarse collision mesh then looks as faceted as it is, not smoothed over its
edges.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import coal
import meshcat.geometry as geometry
import numpy as np
from numpy.typing import NDArray

#: COLLADA elements whose triangles three.js merges into the link's buffer.
COLLADA_SURFACES = ("triangles", "polylist", "polygons", "trifans", "tristrips")


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def collada_parts_agree(path: str | Path) -> bool:
    """Whether every surface primitive of a COLLADA file carries the same vertex attributes.

    A primitive's attributes are its ``<input>`` semantics (with their ``set``, since a
    second ``TEXCOORD`` set is a second attribute), its ``VERTEX`` input expanded into the
    inputs of the ``<vertices>`` element it names. A file that cannot be read disagrees.
    """
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError):
        return False
    vertex_inputs: dict[str, frozenset[tuple[str, str]]] = {}
    for element in root.iter():
        if _local(element.tag) == "vertices" and element.get("id"):
            vertex_inputs[element.get("id", "")] = frozenset(
                (child.get("semantic", ""), child.get("set", "0")) for child in element if _local(child.tag) == "input"
            )
    signatures = set()
    for element in root.iter():
        if _local(element.tag) not in COLLADA_SURFACES:
            continue
        signature: set[tuple[str, str]] = set()
        for child in element:
            if _local(child.tag) != "input":
                continue
            semantic = child.get("semantic", "")
            if semantic == "VERTEX":
                signature |= vertex_inputs.get(child.get("source", "").lstrip("#"), frozenset({("?", "?")}))
            else:
                signature.add((semantic, child.get("set", "0")))
        signatures.add(frozenset(signature))
    return len(signatures) <= 1


def mesh_triangles(path: str) -> tuple[NDArray[np.float32], NDArray[np.uint32]]:
    """The triangles of a mesh file at unit scale, as assimp reads them: ``(3M, 3)`` vertices
    in the mesh's own frame [the file's units] and ``(M, 3)`` faces, three vertices of its
    own per face (see the module's docstring).

    The geometry object's ``meshScale`` is not applied: the viewer scales the placement, as
    it does for the meshes the browser parses.
    """
    bvh = coal.MeshLoader().load(path, np.ones(3))
    vertices = np.asarray(bvh.vertices(), dtype=np.float64).reshape(-1, 3)
    faces = np.array([[bvh.tri_indices(k)[i] for i in range(3)] for k in range(bvh.num_tris)], dtype=np.int64).reshape(
        -1, 3
    )
    corners = vertices[faces.reshape(-1)].astype(np.float32)
    return corners, np.arange(corners.shape[0], dtype=np.uint32).reshape(-1, 3)


def browser_mesh(path: str) -> geometry.TriangularMeshGeometry | None:
    """What to send the browser for the mesh file at ``path``: ``None`` to send the file itself
    (a COLLADA file whose parts agree), else its triangles (:func:`mesh_triangles`), or
    ``None`` too when assimp finds no triangle in it, so the browser's own parser tries."""
    if Path(path).suffix.lower() == ".dae" and collada_parts_agree(path):
        return None
    try:
        vertices, faces = mesh_triangles(path)
    except (RuntimeError, ValueError):
        return None
    if faces.shape[0] == 0:
        return None
    return geometry.TriangularMeshGeometry(vertices, faces)
