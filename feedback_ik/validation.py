"""URDF validation: every structural mistake named precisely, before Pinocchio sees the file.

Pinocchio's own message for a broken URDF is "The XML stream does not contain a valid URDF
model", with the reason printed to standard error; and it accepts a zero-norm joint axis
without a word. :func:`validate_urdf` checks the kinematic tree first and raises a
:class:`~feedback_ik.exceptions.URDFError` that names the file, the element, the value and
what was expected.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

from .exceptions import URDFError

#: Joint types that have an axis, and those that have position limits.
_AXIS_JOINTS = {"revolute", "continuous", "prismatic", "planar"}
_LIMITED_JOINTS = {"revolute", "prismatic"}
_JOINT_TYPES = {"revolute", "continuous", "prismatic", "fixed", "floating", "planar"}


def _numbers(text: str | None, count: int, where: str, attribute: str, default: str) -> list[float]:
    """Parse ``count`` finite numbers from an attribute, or raise naming it."""
    raw = default if text is None else text
    try:
        values = [float(token) for token in raw.split()]
    except ValueError:
        raise URDFError(f"{where}: {attribute}={raw!r} is not {count} numbers") from None
    if len(values) != count:
        raise URDFError(f"{where}: {attribute}={raw!r} has {len(values)} values, expected {count}")
    if not all(math.isfinite(v) for v in values):
        raise URDFError(f"{where}: {attribute}={raw!r} has a NaN or an infinity; expected finite numbers")
    return values


def _check_origin(element: ET.Element, where: str) -> None:
    origin = element.find("origin")
    if origin is not None:
        _numbers(origin.get("xyz"), 3, f"{where} <origin>", "xyz", "0 0 0")
        _numbers(origin.get("rpy"), 3, f"{where} <origin>", "rpy", "0 0 0")


def validate_urdf(root: ET.Element, origin: str) -> None:
    """Check a parsed URDF's kinematic tree.

    Checks, in order: link names (present, unique); joint names (present, unique), types,
    parents and children (present, naming existing links, no link with two parents, no
    cycle); origins and axes (finite; axes not zero); limits (finite, ``lower <= upper``);
    mimic joints (naming an existing joint).

    Args:
        root: The ``<robot>`` element.
        origin: The file, or ``<URDF string>``, for messages.

    Raises:
        URDFError: for the first problem found.
    """
    links: dict[str, None] = {}  # insertion-ordered, with O(1) membership
    for index, link in enumerate(root.findall("link")):
        name = link.get("name")
        if not name:
            raise URDFError(f"{origin}: <link> number {index + 1} has no name")
        if name in links:
            raise URDFError(f"{origin}: two links are named {name!r}; link names must be unique")
        links[name] = None

    joints: dict[str, ET.Element] = {}
    parent_of: dict[str, tuple[str, str]] = {}  # child link -> (parent link, joint)
    for index, joint in enumerate(root.findall("joint")):
        name = joint.get("name")
        if not name:
            raise URDFError(f"{origin}: <joint> number {index + 1} has no name")
        where = f"{origin}: joint {name!r}"
        if name in joints:
            raise URDFError(f"{origin}: two joints are named {name!r}; joint names must be unique")
        joints[name] = joint
        kind = joint.get("type")
        if kind not in _JOINT_TYPES:
            raise URDFError(f"{where} has type {kind!r}; expected one of {', '.join(sorted(_JOINT_TYPES))}")
        ends = {}
        for end in ("parent", "child"):
            element = joint.find(end)
            link = None if element is None else element.get("link")
            if not link:
                raise URDFError(f"{where} has no <{end} link=...>")
            if link not in links:
                raise URDFError(f"{where} names {end} link {link!r}, which does not exist; links: {_listing(links)}")
            ends[end] = link
        if ends["child"] in parent_of:
            other = parent_of[ends["child"]][1]
            raise URDFError(
                f"{where}: link {ends['child']!r} is already the child of joint {other!r}; a link has one parent"
            )
        if ends["child"] == ends["parent"]:
            raise URDFError(f"{where} connects link {ends['child']!r} to itself")
        parent_of[ends["child"]] = (ends["parent"], name)
        _check_origin(joint, where)
        if kind in _AXIS_JOINTS:
            axis = joint.find("axis")
            if axis is not None and axis.get("xyz") is None:
                # The URDF spec defaults to (1, 0, 0), but urdfdom (and so Pinocchio) reads a
                # zero vector: a joint that moves nothing. Refuse the ambiguity.
                raise URDFError(f'{where} <axis> has no xyz; expected a direction such as xyz="0 0 1"')
            values = _numbers(None if axis is None else axis.get("xyz"), 3, f"{where} <axis>", "xyz", "1 0 0")
            norm = math.hypot(*values)
            if norm < 1e-9:
                raise URDFError(f"{where} <axis> xyz={values} has zero norm; expected a direction")
            if norm > 1e100:
                raise URDFError(f"{where} <axis> xyz={values} is too large to normalise; expected a unit direction")
        if kind in _LIMITED_JOINTS:
            limit = joint.find("limit")
            if limit is None:
                raise URDFError(f"{where} is {kind} but has no <limit>; expected lower, upper, effort and velocity")
            bounds = []
            for attribute in ("lower", "upper"):
                bounds.append(_numbers(limit.get(attribute), 1, f"{where} <limit>", attribute, "0")[0])
            if bounds[0] > bounds[1]:
                raise URDFError(f"{where} <limit> has lower={bounds[0]} > upper={bounds[1]}")
            for attribute in ("effort", "velocity"):
                if limit.get(attribute) is not None:
                    _numbers(limit.get(attribute), 1, f"{where} <limit>", attribute, "0")

    for name, joint in joints.items():
        mimic = joint.find("mimic")
        if mimic is not None and mimic.get("joint") not in joints:
            raise URDFError(
                f"{origin}: joint {name!r} mimics joint {mimic.get('joint')!r}, which does not exist; "
                f"joints: {_listing(joints)}"
            )

    _check_tree(links, parent_of, origin)


def _listing(names: dict[str, object], most: int = 20) -> str:
    """The names, comma-separated; the first ``most`` and a count when there are more."""
    shown = list(names)[:most]
    rest = len(names) - len(shown)
    return ", ".join(shown) + (f", ... ({rest} more)" if rest > 0 else "")


def _check_tree(links: dict[str, None], parent_of: dict[str, tuple[str, str]], origin: str) -> None:
    """Check that the parent map is one tree: no cycle, one root.

    Each link is walked up towards the root until a link already proven to reach the root
    is met, so every link is visited once: linear in the number of links, whatever the depth.

    Raises:
        URDFError: naming the cycle, or the roots when there are several.
    """
    reaches_root: set[str] = set()
    for start in links:
        path: dict[str, None] = {}
        link = start
        while link not in reaches_root and link in parent_of:
            if link in path:
                chain = list(path)
                loop = " -> ".join([*chain[chain.index(link) :], link])
                raise URDFError(f"{origin}: the joints form a cycle: {loop}; a URDF must be a tree")
            path[link] = None
            link = parent_of[link][0]
        reaches_root.update(path)
        reaches_root.add(link)
    roots = {link: None for link in links if link not in parent_of}
    if len(roots) != 1:
        raise URDFError(
            f"{origin}: the links form {len(roots)} separate trees (roots: {_listing(roots)}); expected one"
        )
