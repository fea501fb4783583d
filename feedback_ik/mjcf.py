"""MuJoCo MJCF models (the MuJoCo Menagerie's format), read through Pinocchio's MJCF parser.

:func:`~feedback_ik.loading.load_urdf` takes an MJCF file (or its text) wherever it takes a
URDF: the document's root element decides. Pinocchio builds the bodies under ``<worldbody>``
(hinge and slide joints, ``range`` in the compiler's angle unit, ``euler``/``quat``/``axisangle``
frames, sites as operational frames) and their visual and collision geometries. Its parser
builds the first top-level body only, so every top-level body is put under one fixed body
first (:data:`WORLD_BODY`): the whole file is in the model, both branches of a closed chain
too. The ``connect`` and ``weld`` equality constraints become the robot's loop closures
(:func:`mjcf_defaults`, :attr:`feedback_ik.robot.Robot.loops`); the others (joint couplings,
tendons) are named in a warning, never dropped silently.

A floating base is added here, as :func:`~feedback_ik.urdf.build_model` adds it to a URDF
(a root joint named ``root_joint``), since Pinocchio 4.1's MJCF parser ignores the root
joint it is given.
"""

from __future__ import annotations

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


#: What may come before the root element: a declaration, comments, a DOCTYPE (start, end).
_PROLOG = (("<?", "?>"), ("<!--", "-->"), ("<!", ">"))
#: MJCF's equality constraints, which a Pinocchio model does not enforce.
_EQUALITY_KINDS = ("connect", "weld", "joint", "tendon", "flex", "distance")


def is_mjcf(xml: str) -> bool:
    """Whether this XML text is an MJCF model (its root element is ``<mujoco>``)."""
    return root_element_is(xml, "mujoco")


def root_element_is(xml: str, tag: str) -> bool:
    """Whether this XML text's root element is ``<tag>``: after any declaration, comments and
    DOCTYPE, read without a regular expression over the prolog (no backtracking on large or
    hostile text)."""
    start = 0
    while True:
        start = len(xml) - len(xml[start:].lstrip()) if start < len(xml) else start
        opening = next(((begin, end) for begin, end in _PROLOG if xml.startswith(begin, start)), None)
        if opening is None:
            root = f"<{tag}"
            return xml.startswith(root, start) and xml[start + len(root) : start + len(root) + 1] in (
                " ",
                "\t",
                "\r",
                "\n",
                "/",
                ">",
            )
        close = xml.find(opening[1], start + len(opening[0]))
        if close < 0:
            return False
        start = close + len(opening[1])


#: The body that :func:`_prepared_text` puts every top-level body under.
WORLD_BODY = "feedback_ik_world"
#: The compiler's folder attributes, and the elements whose ``file`` is a path.
_FOLDERS = ("meshdir", "texturedir", "assetdir")


def _prepared_text(document: UrdfDocument) -> str | None:
    """The MJCF text to build, where the file's own would lose something; ``None`` to build
    the file as it is.

    Pinocchio's parser builds the first body under ``<worldbody>`` only; every top-level body
    is put under one fixed body (:data:`WORLD_BODY`), so that each branch of a closed chain,
    and each object of a scene, is in the model. The text is then built from a temporary
    folder, so the compiler's folders and the ``<include>`` paths are made absolute.
    """
    root = _root(document)
    world = root.find("worldbody")
    bodies = [] if world is None else world.findall("body")
    if len(bodies) < 2:
        return None
    wrapper = ET.Element("body", {"name": WORLD_BODY})
    for body in bodies:
        world.remove(body)  # type: ignore[union-attr]
        wrapper.append(body)
    world.append(wrapper)  # type: ignore[union-attr]
    if document.path is not None:
        base = document.path.parent
        compilers = root.findall("compiler") or [ET.SubElement(root, "compiler")]
        for compiler in compilers:
            for folder in _FOLDERS:
                compiler.set(folder, str((base / compiler.get(folder, "")).resolve()))
        for include in root.iter("include"):
            if include.get("file"):
                include.set("file", str((base / include.get("file", "")).resolve()))
    return ET.tostring(root, encoding="unicode")


@contextmanager
def _mjcf_file(document: UrdfDocument) -> Iterator[str]:
    """A path Pinocchio's parser can open: the document's file, or its text (as
    :func:`_prepared_text` prepares it) in a temporary one."""
    text = _prepared_text(document)
    if text is None and document.path is not None:
        yield str(document.path)
        return
    with tempfile.TemporaryDirectory(prefix="feedback-ik-mjcf-") as folder:
        path = Path(folder) / "model.xml"
        path.write_text(document.xml if text is None else text, encoding="utf-8")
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
    for _, _, _, frame_a, frame_b in _closure_frames(root, model):
        if frame_a is not None and frame_b is not None:
            model.addFrame(frame_a, False)
            model.addFrame(frame_b, False)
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
    """Say what of the file the model does not hold: the equality constraints that are not
    closures (:func:`mjcf_defaults` makes closures of ``connect`` and ``weld``)."""
    left = [
        f"{element.tag} {element.get('name') or '/'.join(filter(None, _ends(element)))}"
        for equality in root.iter("equality")
        for element in equality
        if element.tag in _EQUALITY_KINDS and element.tag not in ("connect", "weld")
    ]
    if left:
        warnings.warn(
            FeedbackIKWarning(
                f"{origin}: its <equality> constraints ({', '.join(left)}) are not enforced: the model holds only its "
                "connect and weld constraints, as loop closures"
            ),
            stacklevel=4,
        )


def _closure_frames(
    root: ET.Element, model: pin.Model
) -> list[tuple[str, str, str, pin.Frame | None, pin.Frame | None]]:
    """For each ``connect`` and ``weld`` of the file: the two frames the closure holds together
    and, where the file names bodies, the frames to add for them (at the configuration of
    zeros, MuJoCo's ``qpos0``, the two coincide)."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    found = []
    for index, element in enumerate(element for equality in root.iter("equality") for element in equality):
        if element.tag not in ("connect", "weld"):
            continue
        kind = "ball" if element.tag == "connect" else "weld"
        site1, site2 = element.get("site1"), element.get("site2")
        if site1 and site2:
            found.append((site1, site2, kind, None, None))
            continue
        body1, body2 = element.get("body1"), element.get("body2") or WORLD_BODY
        if not body1 or not model.existFrame(body1) or not model.existFrame(body2):
            raise URDFError(f"<{element.tag}> {element.get('name') or index}: no body {body1 or body2!r} in the model")
        first, second = model.getFrameId(body1), model.getFrameId(body2)
        if kind == "ball":
            anchor = np.array([float(v) for v in element.get("anchor", "0 0 0").split()])
            on_first = pin.SE3(np.eye(3), anchor)
        else:
            on_first = pin.SE3.Identity()
        world = data.oMf[first] * on_first
        on_second = data.oMf[second].actInv(world)
        name = f"feedback_ik_{element.tag}{index}"
        frame_a = pin.Frame(
            f"{name}_a", model.frames[first].parentJoint, first, model.frames[first].placement * on_first,
            pin.FrameType.OP_FRAME,
        )  # fmt: skip
        frame_b = pin.Frame(
            f"{name}_b", model.frames[second].parentJoint, second, model.frames[second].placement * on_second,
            pin.FrameType.OP_FRAME,
        )  # fmt: skip
        found.append((frame_a.name, frame_b.name, kind, frame_a, frame_b))
    return found


def mjcf_defaults(document: UrdfDocument) -> tuple[np.ndarray | None, tuple[tuple[str, str, str], ...]]:
    """What an MJCF file says of its robot beyond the tree, from one build of its model.

    Returns:
        The configuration of its ``<key name="home">`` (Pinocchio reads keyframes into
        ``model.referenceConfigurations``, free joints' quaternions in its own order), or
        ``None``; and the loop closures of its ``connect`` and ``weld`` equality constraints, as
        :attr:`feedback_ik.robot.Robot.loops`: ``(frame_a, frame_b, kind)``, on the frames that
        :func:`build_mjcf_model` adds (``feedback_ik_connect<i>_a`` on ``body1`` at ``anchor``,
        ``..._b`` on ``body2`` where that point is at the configuration of zeros), or on the
        file's sites.

    Raises:
        URDFError: if the model cannot be built (Pinocchio checks each key's size).
    """
    with warnings.catch_warnings():  # build_mjcf_model says what the model leaves out, once
        warnings.simplefilter("ignore", FeedbackIKWarning)
        model = build_mjcf_model(document)
    references = model.referenceConfigurations
    home = np.array(references["home"], dtype=float) if "home" in references else None
    loops = tuple((a, b, kind) for a, b, kind, _, _ in _closure_frames(_root(document), model))
    return home, loops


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
