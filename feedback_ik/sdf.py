"""SDFormat models (Gazebo's format, Cassie's in example-robot-data), read as a URDF spanning
tree and its loop closures.

Pinocchio 4.1's PyPI build cannot read SDF (``buildModelsFromSdf`` fails in its legacy
builder), so :func:`~feedback_ik.urdf.read_urdf` turns an SDF document into the URDF of its
spanning tree, and every joint that the tree leaves out into a loop closure
(:attr:`feedback_ik.urdf.UrdfDocument.loops`, then :attr:`feedback_ik.robot.Robot.loops`):

* the tree grows from the model's root link (the one link that is no joint's child), breadth
  first; a joint whose child the tree has already reached closes a loop;
* SDF poses (version 1.4 to 1.6 semantics) are a link's in the model frame and a joint's in its
  child link's frame; each URDF link frame is its parent joint's frame, so the inertial,
  visual and collision origins are expressed again in it;
* a joint axis is in the joint frame (``use_parent_model_frame`` puts it in the model frame);
  a revolute joint without limits is continuous, a ``ball`` joint in the tree becomes three
  continuous revolute joints (``<name>_x``, ``_y``, ``_z``);
* a cut joint becomes two frames at its place, ``<name>_parent`` on its parent link and
  ``<name>_child`` on its child link, closed by a ``"ball"`` closure (a ``fixed`` joint: a
  ``"weld"``); a cut revolute joint is held as a ball, which a planar loop needs and a
  spatial one loosens (named in a warning);
* ``model://`` mesh URIs become ``package://`` URIs, which the URDF's resolve as usual.

At its joints' zero the SDF model is assembled by construction: every closure holds there.
"""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET
from xml.sax.saxutils import quoteattr

import numpy as np
import pinocchio as pin

from .exceptions import FeedbackIKWarning, URDFError
from .mjcf import root_element_is

__all__ = ["is_sdf", "sdf_to_urdf"]

_SUPPORTED = ("revolute", "continuous", "prismatic", "fixed", "ball")


def is_sdf(xml: str) -> bool:
    """Whether the text is an SDFormat document (its root element is ``<sdf>``)."""
    return root_element_is(xml, "sdf")


def _numbers(element: ET.Element | None, count: int, what: str) -> list[float]:
    text = (element.text or "").split() if element is not None else []
    if not text:
        return [0.0] * count
    try:
        values = [float(value) for value in text]
    except ValueError:
        raise URDFError(f"{what}: {' '.join(text)!r} is not {count} numbers") from None
    if len(values) != count or not all(math.isfinite(value) for value in values):
        raise URDFError(f"{what}: {' '.join(text)!r} is not {count} finite numbers")
    return values


def _pose(element: ET.Element, what: str) -> pin.SE3:
    """The ``<pose>`` child of ``element`` (``x y z roll pitch yaw``), identity when absent."""
    pose = element.find("pose")
    if pose is not None and (pose.get("relative_to") or pose.get("frame")):
        raise URDFError(
            f"{what}: a pose relative to {pose.get('relative_to') or pose.get('frame')!r}; expected SDF 1.6 poses "
            "(a link's in the model frame, a joint's in its child link's)"
        )
    values = _numbers(pose, 6, f"{what} <pose>")
    return pin.SE3(pin.rpy.rpyToMatrix(*values[3:]), np.array(values[:3]))


def _origin(placement: pin.SE3) -> str:
    xyz = " ".join(repr(float(value)) for value in placement.translation)
    rpy = " ".join(repr(float(value)) for value in pin.rpy.matrixToRpy(placement.rotation))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def _geometry(element: ET.Element, what: str) -> str:
    """A URDF ``<geometry>`` from an SDF one (box, cylinder, sphere, mesh), or ``""``."""
    geometry = element.find("geometry")
    if geometry is None:
        return ""
    box, cylinder, sphere, mesh = (geometry.find(kind) for kind in ("box", "cylinder", "sphere", "mesh"))
    if box is not None:
        size = " ".join(map(repr, _numbers(box.find("size"), 3, f"{what} box size")))
        return f'<geometry><box size="{size}"/></geometry>'
    if cylinder is not None:
        radius = _numbers(cylinder.find("radius"), 1, f"{what} cylinder radius")[0]
        length = _numbers(cylinder.find("length"), 1, f"{what} cylinder length")[0]
        return f'<geometry><cylinder radius="{radius!r}" length="{length!r}"/></geometry>'
    if sphere is not None:
        radius = _numbers(sphere.find("radius"), 1, f"{what} sphere radius")[0]
        return f'<geometry><sphere radius="{radius!r}"/></geometry>'
    if mesh is not None:
        uri = (mesh.findtext("uri") or "").strip()
        if uri.startswith("model://"):
            uri = "package://" + uri[len("model://") :]
        scale = mesh.find("scale")
        scaled = "" if scale is None else f' scale="{" ".join(map(repr, _numbers(scale, 3, f"{what} mesh scale")))}"'
        return f"<geometry><mesh filename={quoteattr(uri)}{scaled}/></geometry>"
    return ""


def _link(name: str, link: ET.Element, frame_to_link: pin.SE3) -> str:
    """The URDF ``<link>`` of an SDF link whose URDF frame sits at ``frame_to_link`` (the
    SDF link frame in the URDF link frame)."""
    parts = []
    inertial = link.find("inertial")
    if inertial is not None:
        where = f"SDF link {name!r} <inertial>"
        mass = _numbers(inertial.find("mass"), 1, f"{where} mass")[0]
        inertia = inertial.find("inertia")

        def moment(key: str) -> float:
            return _numbers(inertia.find(key) if inertia is not None else None, 1, f"{where} {key}")[0]

        moments = " ".join(f'{key}="{moment(key)!r}"' for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))
        parts.append(
            f'<inertial>{_origin(frame_to_link * _pose(inertial, where))}<mass value="{mass!r}"/>'
            f"<inertia {moments}/></inertial>"
        )
    for kind in ("visual", "collision"):
        for index, shape in enumerate(link.findall(kind)):
            where = f"SDF link {name!r} <{kind}> {index}"
            geometry = _geometry(shape, where)
            if geometry:
                parts.append(f"<{kind}>{_origin(frame_to_link * _pose(shape, where))}{geometry}</{kind}>")
    return f"<link name={quoteattr(name)}>{''.join(parts)}</link>"


def _joint_text(
    name: str, kind: str, parent: str, child: str, origin: pin.SE3, axis: np.ndarray, limit: tuple[float, float] | None
) -> str:
    text = f"<joint name={quoteattr(name)} type={quoteattr(kind)}><parent link={quoteattr(parent)}/>"
    text += f"<child link={quoteattr(child)}/>{_origin(origin)}"
    if kind != "fixed":
        text += f'<axis xyz="{" ".join(repr(float(value)) for value in axis)}"/>'
    if limit is not None:
        text += f'<limit lower="{limit[0]!r}" upper="{limit[1]!r}" effort="100" velocity="10"/>'
    return text + "</joint>"


def sdf_to_urdf(xml: str, origin: str) -> tuple[str, tuple[tuple[str, str, str], ...]]:
    """The URDF text of an SDF model's spanning tree, and its loop closures (see the module
    docstring).

    Args:
        xml: The SDF text.
        origin: Where it came from, for messages.

    Returns:
        The URDF text and the closures ``(frame_a, frame_b, kind)``.

    Raises:
        URDFError: for text that is not SDF with one model, a joint that names a link the model
            lacks, a joint type this reader does not build (``universal``, ``screw``,
            ``gearbox``...), or a pose relative to a named frame (SDF 1.7).
    """
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as error:
        raise URDFError(f"{origin} is not valid XML: {error}") from error
    models = root.findall("model")
    if root.tag != "sdf" or len(models) != 1:
        raise URDFError(f"{origin}: expected an <sdf> document with one <model>, got {len(models)} models")
    model = models[0]
    links = {link.get("name", ""): link for link in model.findall("link")}
    if not links:
        raise URDFError(f"{origin}: its model has no <link>")
    placements = {name: _pose(link, f"{origin}: SDF link {name!r}") for name, link in links.items()}
    joints = model.findall("joint")
    to_world = [joint for joint in joints if joint.findtext("parent", "").strip() == "world"]
    if to_world:  # a simulator's fixture (Gazebo's world link): the model's root is its child
        joints = [joint for joint in joints if joint not in to_world]
        warnings.warn(
            FeedbackIKWarning(
                f"{origin}: joints {[joint.get('name') for joint in to_world]} attach the model to the world; they "
                "are left out, and the model's root link is their child (give floating_base= for a moving base)"
            ),
            stacklevel=3,
        )
    for joint in joints:
        name, kind = joint.get("name", ""), joint.get("type", "")
        ends = (joint.findtext("parent", "").strip(), joint.findtext("child", "").strip())
        if kind not in _SUPPORTED:
            raise URDFError(
                f"{origin}: SDF joint {name!r} is of type {kind!r}; expected one of {', '.join(_SUPPORTED)} "
                "(a gearbox or screw joint couples joints: use the model without them, such as cassie_v2.sdf)"
            )
        for end in ends:
            if end != "world" and end not in links:
                raise URDFError(f"{origin}: SDF joint {name!r} names link {end!r}, which the model lacks")
    children = {joint.findtext("child", "").strip() for joint in joints}
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise URDFError(f"{origin}: expected one root link (no joint's child), found {roots or 'none'}")
    parent_joint: dict[str, ET.Element | None] = {roots[0]: None}
    tree: list[ET.Element] = []
    frontier = [roots[0]]
    while frontier:  # breadth first, in the file's order
        reached = []
        for link in frontier:
            for joint in joints:
                child = joint.findtext("child", "").strip()
                if joint.findtext("parent", "").strip() == link and child not in parent_joint:
                    parent_joint[child] = joint
                    tree.append(joint)
                    reached.append(child)
        frontier = reached
    cut = [joint for joint in joints if joint not in tree]
    missing = [name for name in links if name not in parent_joint]
    if missing:
        raise URDFError(f"{origin}: links {missing} are not connected to the root link {roots[0]!r}")

    def frame(link: str) -> pin.SE3:
        """The URDF frame of ``link`` in the model frame: its parent joint's frame."""
        joint = parent_joint[link]
        return (
            placements[link] if joint is None else placements[link] * _pose(joint, f"SDF joint {joint.get('name')!r}")
        )

    out = [f"<robot name={quoteattr(model.get('name', 'sdf_model'))}>"]
    for name, link in links.items():
        out.append(_link(name, link, frame(name).inverse() * placements[name]))
    for joint in tree:
        name, kind = joint.get("name", ""), joint.get("type", "")
        parent, child = joint.findtext("parent", "").strip(), joint.findtext("child", "").strip()
        placement = frame(parent).inverse() * frame(child)
        axis_element = joint.find("axis")
        axis = np.array(
            _numbers(axis_element.find("xyz") if axis_element is not None else None, 3, f"joint {name!r} axis")
        )
        if axis_element is not None and (axis_element.findtext("use_parent_model_frame", "").strip() in ("1", "true")):
            axis = frame(child).rotation.T @ axis
        limit = None
        limits = axis_element.find("limit") if axis_element is not None else None
        if kind in ("revolute", "prismatic") and limits is not None and limits.find("lower") is not None:
            lower = _numbers(limits.find("lower"), 1, f"joint {name!r} lower")[0]
            upper = _numbers(limits.find("upper"), 1, f"joint {name!r} upper")[0]
            limit = (lower, upper)
        elif kind == "revolute":
            kind = "continuous"
        elif kind == "prismatic":
            raise URDFError(f"{origin}: SDF prismatic joint {name!r} has no limits; expected <lower> and <upper>")
        if kind == "ball":  # three continuous revolute joints through two massless links
            previous = parent
            for index, letter in enumerate("xyz"):
                last = letter == "z"
                link = child if last else f"{name}_{letter}_link"
                if not last:
                    out.append(f"<link name={quoteattr(link)}/>")
                origin_here = placement if index == 0 else pin.SE3.Identity()
                out.append(
                    _joint_text(f"{name}_{letter}", "continuous", previous, link, origin_here, np.eye(3)[index], None)
                )
                previous = link
            continue
        if np.linalg.norm(axis) == 0.0 and kind != "fixed":
            raise URDFError(f"{origin}: SDF joint {name!r} has a zero axis")
        out.append(_joint_text(name, kind, parent, child, placement, axis, limit))
    loops = []
    loosened = []
    for joint in cut:
        name, kind = joint.get("name", ""), joint.get("type", "")
        parent, child = joint.findtext("parent", "").strip(), joint.findtext("child", "").strip()
        at = placements[child] * _pose(joint, f"SDF joint {name!r}")
        for side, link in (("parent", parent), ("child", child)):
            out.append(f"<link name={quoteattr(f'{name}_{side}')}/>")
            out.append(
                _joint_text(
                    f"{name}_{side}_frame",
                    "fixed",
                    link,
                    f"{name}_{side}",
                    frame(link).inverse() * at,
                    np.zeros(3),
                    None,
                )
            )
        loops.append((f"{name}_parent", f"{name}_child", "weld" if kind == "fixed" else "ball"))
        if kind in ("revolute", "continuous", "prismatic"):
            loosened.append(name)
    if loosened:
        warnings.warn(
            FeedbackIKWarning(
                f"{origin}: the loops cut at joints {loosened} are held as ball closures (their positions), which a "
                "planar loop needs; a spatial loop is then looser than the joint"
            ),
            stacklevel=3,
        )
    out.append("</robot>")
    return "\n".join(out), tuple(loops)
