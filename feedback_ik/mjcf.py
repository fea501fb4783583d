"""MuJoCo MJCF models (the MuJoCo Menagerie's format), read through Pinocchio's MJCF parser.

:func:`~feedback_ik.loading.load_urdf` takes an MJCF file (or its text) wherever it takes a
URDF: the document's root element decides. Pinocchio builds the kinematic tree of the first
body under ``<worldbody>`` (hinge and slide joints, ``range`` in the compiler's angle unit,
``euler``/``quat``/``axisangle`` frames, sites as operational frames), and its visual and
collision geometries. What the parser leaves out is said, never dropped silently: the other
top-level bodies, and ``<equality>`` constraints (loop closures, joint couplings), which the
model does not enforce.

A floating base is added here, as :func:`~feedback_ik.urdf.build_model` adds it to a URDF
(a root joint named ``root_joint``), since Pinocchio 4.1's MJCF parser ignores the root
joint it is given.
"""

from __future__ import annotations

import re
import tempfile
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Protocol

import numpy as np
import pinocchio as pin

from .exceptions import FeedbackIKWarning, URDFError
from .native import captured_stderr, one_line


class UrdfDocument(Protocol):
    """What this module reads of a :class:`feedback_ik.urdf.UrdfDocument` (which imports it)."""

    xml: str
    path: Path | None

    @property
    def origin(self) -> str: ...


_MJCF_ROOT = re.compile(r"<mujoco[\s/>]")
#: What may come before the root element: a declaration, comments, a DOCTYPE (start, end).
_PROLOG = (("<?", "?>"), ("<!--", "-->"), ("<!", ">"))
#: MJCF's equality constraints, which a Pinocchio model does not enforce.
_EQUALITY_KINDS = ("connect", "weld", "joint", "tendon", "flex", "distance")


def is_mjcf(xml: str) -> bool:
    """Whether this XML text is an MJCF model (its root element is ``<mujoco>``)."""
    start = 0
    while True:
        start = len(xml) - len(xml[start:].lstrip()) if start < len(xml) else start
        opening = next(((begin, end) for begin, end in _PROLOG if xml.startswith(begin, start)), None)
        if opening is None:
            return _MJCF_ROOT.match(xml, start) is not None
        close = xml.find(opening[1], start + len(opening[0]))
        if close < 0:
            return False
        start = close + len(opening[1])


@contextmanager
def _mjcf_file(document: UrdfDocument) -> Iterator[str]:
    """A path Pinocchio's parser can open: the document's file, or its text in a temporary one
    (a string's relative ``<include>`` and mesh paths then resolve from nowhere)."""
    if document.path is not None:
        yield str(document.path)
        return
    with tempfile.TemporaryDirectory(prefix="feedback-ik-mjcf-") as folder:
        path = Path(folder) / "model.xml"
        path.write_text(document.xml, encoding="utf-8")
        yield str(path)


def _root(document: UrdfDocument) -> ET.Element:
    try:
        root = ET.fromstring(document.xml)
    except ET.ParseError as error:
        raise URDFError(f"{document.origin} is not valid XML: {error}") from error
    if root.find("worldbody") is None and root.find("include") is None:
        raise URDFError(f"{document.origin}: <mujoco> has no <worldbody>; an MJCF model needs one with a <body>")
    return root


def build_mjcf_model(document: UrdfDocument, floating_base: str | None = None) -> pin.Model:
    """The Pinocchio model of an MJCF document.

    Args:
        document: The MJCF file or text.
        floating_base: ``None``, ``"free-flyer"`` or ``"planar"``: a root joint named
            ``root_joint`` between the world and the first body.

    Raises:
        URDFError: if the XML is malformed, has no ``<worldbody>``, Pinocchio rejects it, or
            ``floating_base`` is given for a model whose base has a free joint already.
    """
    root = _root(document)
    try:
        with _mjcf_file(document) as path, captured_stderr():
            model = pin.buildModelFromMJCF(path)
    except (ValueError, RuntimeError, OSError) as error:
        hint = (
            "; each <key qpos> holds one number per joint coordinate of the model (7 for a free joint)"
            if "Keyframe" in str(error)
            else ""
        )
        raise URDFError(
            f"Pinocchio could not build a model from the MJCF {document.origin}: {one_line(error)}{hint}"
        ) from error
    if model.nq == 0:
        raise URDFError(f"{document.origin}: the MJCF's first body moves no joint; expected a robot with joints")
    if floating_base is not None:
        if model.joints[1].shortname() == "JointModelFreeFlyer":
            raise URDFError(
                f"{document.origin}: floating_base={floating_base!r} adds a root joint, but the MJCF's base has a "
                f"free joint ({model.names[1]!r}) already, so its base moves already; load it without floating_base"
            )
        model = _with_root_joint(model, floating_base)
    _warn_left_out(root, model, document.origin)
    return model


def _with_root_joint(model: pin.Model, kind: str) -> pin.Model:
    base = pin.Model()
    base.name = model.name
    joint = pin.JointModelFreeFlyer() if kind == "free-flyer" else pin.JointModelPlanar()
    index = base.addJoint(0, joint, pin.SE3.Identity(), "root_joint")
    frame = base.addFrame(pin.Frame("root_joint", index, 0, pin.SE3.Identity(), pin.FrameType.JOINT))
    return pin.appendModel(base, model, frame, pin.SE3.Identity())


def _warn_left_out(root: ET.Element, model: pin.Model, origin: str) -> None:
    """Say what of the file the model does not hold."""
    world = root.find("worldbody")
    built = {frame.name for frame in model.frames}
    if world is not None:
        left = [body.get("name", "(unnamed)") for body in world.findall("body") if body.get("name") not in built]
        if left:
            warnings.warn(
                FeedbackIKWarning(
                    f"{origin}: Pinocchio's MJCF parser builds the first body tree of <worldbody> only; the "
                    f"top-level {'bodies' if len(left) > 1 else 'body'} {', '.join(map(repr, left))} and "
                    "what they carry are not in the model"
                ),
                stacklevel=4,
            )
    constraints = [
        f"{element.tag} {element.get('name') or '/'.join(filter(None, _ends(element)))}"
        for equality in root.iter("equality")
        for element in equality
        if element.tag in _EQUALITY_KINDS
    ]
    if constraints:
        warnings.warn(
            FeedbackIKWarning(
                f"{origin}: its <equality> constraints ({', '.join(constraints)}) are not enforced: the model is "
                "the kinematic tree without them, so a closed loop or a coupling may open"
            ),
            stacklevel=4,
        )


def keyframe_home(document: UrdfDocument) -> np.ndarray | None:
    """The configuration of the MJCF's ``<key name="home">`` (Pinocchio reads keyframes into
    ``model.referenceConfigurations``, free joints' quaternions in its own order), or ``None``.

    Raises:
        URDFError: if the model cannot be built (Pinocchio checks each key's size).
    """
    with warnings.catch_warnings():  # build_mjcf_model says what the model leaves out, once
        warnings.simplefilter("ignore", FeedbackIKWarning)
        model = build_mjcf_model(document)
    if "home" not in model.referenceConfigurations:
        return None
    return np.array(model.referenceConfigurations["home"], dtype=float)


def _ends(element: ET.Element) -> tuple[str | None, ...]:
    return tuple(element.get(key) for key in ("body1", "body2", "joint1", "joint2", "site1", "site2"))


def build_mjcf_geometry(model: pin.Model, document: UrdfDocument, kind: pin.GeometryType) -> pin.GeometryModel:
    """The visual (or with ``kind`` COLLISION the collision) geometry of an MJCF document,
    for the model built from it (meshes are found from the compiler's ``meshdir``).

    Raises:
        URDFError: if Pinocchio cannot build it, such as for a mesh file that is not there.
    """
    try:
        with _mjcf_file(document) as path, captured_stderr():
            return pin.buildGeomFromMJCF(model, path, kind)
    except (ValueError, RuntimeError, OSError) as error:
        what = "visual" if kind == pin.GeometryType.VISUAL else "collision"
        raise URDFError(
            f"Pinocchio could not build the {what} model of the MJCF {document.origin}: {one_line(error)}"
        ) from error
