"""Read a URDF, given as a file path or as an XML string, into a Pinocchio model."""

from __future__ import annotations

import math
import os
import re
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ._resources import mesh_package_dirs
from .exceptions import FeedbackIKWarning, InvalidParameterError, URDFError, unknown_name_message
from .mjcf import build_mjcf_geometry, build_mjcf_model, is_mjcf
from .native import NativeOutput, captured_stderr, one_line
from .sdf import is_sdf, sdf_to_urdf
from .validation import validate_urdf

UrdfSource = str | os.PathLike[str]


@dataclass(frozen=True)
class UrdfDocument:
    """A URDF's text and, when it came from a file, where that file is.

    Attributes:
        xml: The URDF text (an SDF document's: the URDF of its spanning tree, :mod:`feedback_ik.sdf`).
        path: The file it was read from, or ``None`` for a string.
        loops: The loop closures the document itself declares, ``(frame_a, frame_b, kind)``
            (an SDF model's cut joints); empty for a URDF.
    """

    xml: str
    path: Path | None
    loops: tuple[tuple[str, str, str], ...] = ()

    @property
    def origin(self) -> str:
        """A short name of where the URDF came from, for error messages."""
        return str(self.path) if self.path is not None else "<URDF string>"

    @property
    def is_mjcf(self) -> bool:
        """Whether the text is a MuJoCo MJCF model rather than a URDF (see :mod:`feedback_ik.mjcf`)."""
        return is_mjcf(self.xml)


def read_urdf(source: UrdfSource, xacro_args: Mapping[str, str] | None = None) -> UrdfDocument:
    """Read a URDF from a path or from its XML text.

    A string that holds a ``<`` is taken as XML text (a leading byte-order mark and white
    space are dropped); anything else is a file path. A ``.xacro`` file (or any source given
    ``xacro_args``) is expanded first, through ROS's ``xacro``
    package from PyPI (the ``xacro`` extra; no ROS needed), with ``xacro_args`` as its
    ``<xacro:arg>`` values. An SDF document (root ``<sdf>``) becomes the URDF of its spanning
    tree, with its loops (:mod:`feedback_ik.sdf`).

    Args:
        source: A path to a ``.urdf`` or ``.xacro`` file, or the URDF's XML text.
        xacro_args: The values of the xacro file's ``<xacro:arg>`` directives, by name (what
            ``name:=value`` gives the ``xacro`` command).

    Returns:
        The document.

    Raises:
        URDFError: if the file does not exist or cannot be read, the text is empty, or a xacro
            file cannot be expanded (or ``xacro`` is not installed).
    """
    document = _read_source(source)
    if is_sdf(document.xml):  # Gazebo's SDFormat: its spanning tree as a URDF, and its loops
        xml, loops = sdf_to_urdf(document.xml, document.origin)
        return UrdfDocument(xml=xml, path=document.path, loops=loops)
    suffix = document.path.suffix.lower() if document.path is not None else ""
    if xacro_args is not None or suffix == ".xacro":
        return _expand_xacro(document, dict(xacro_args or {}))
    return document


#: Elements that only a xacro file has.
_XACRO_ELEMENT = re.compile(r"<\s*xacro:(macro|include|property|arg|if|unless|call|element|insert_block)\b")


def _expand_xacro(document: UrdfDocument, args: dict[str, str]) -> UrdfDocument:
    """The URDF that a xacro document expands to; its package URIs are left for
    :mod:`feedback_ik._resources` to resolve, as a URDF's are."""
    for key, value in args.items():
        if not isinstance(key, str) or not isinstance(value, str | int | float) or isinstance(value, bool):
            raise URDFError(f"xacro_args must map argument names to text, got {key!r}: {value!r}")
    try:
        import xacro
    except ImportError:
        raise URDFError(
            f"{document.origin} is a xacro file: expanding it needs xacro (pip install 'feedback-ik[xacro]'), "
            "or expand it yourself (xacro FILE.xacro > robot.urdf) and load the URDF"
        ) from None
    mappings = {key: str(value) for key, value in args.items()}
    try:
        with captured_stderr():
            if document.path is not None:  # includes and $(find ...) are looked up from the file's folder
                tree = xacro.process_file(str(document.path), mappings=mappings)
            else:
                tree = xacro.parse(document.xml)
                xacro.process_doc(tree, mappings=mappings)
            expanded = tree.toxml()
    except BaseException as error:  # xacro's own errors, KeyError, NameError, OSError, and its sys.exit
        if isinstance(error, KeyboardInterrupt):
            raise
        raise URDFError(f"{document.origin}: xacro could not expand it: {one_line(error)[:300]}") from None
    return UrdfDocument(xml=expanded, path=document.path)


def _read_source(source: UrdfSource) -> UrdfDocument:
    """The text of a path or the text itself (see :func:`read_urdf`)."""
    if isinstance(source, bytes) or not isinstance(source, str | os.PathLike):
        raise URDFError(
            f"a URDF is a file path (str or pathlib.Path) or its XML text (str), got {type(source).__name__}"
            + (": decode bytes first, such as data.decode('utf-8')" if isinstance(source, bytes) else "")
        )
    if isinstance(source, str) and "<" in source:
        return UrdfDocument(xml=source.lstrip("\ufeff \t\r\n"), path=None)
    if isinstance(source, str) and not source.strip():
        raise URDFError("empty URDF: expected a file path or the URDF's XML text, got ''")
    path = Path(source)
    try:
        is_file = path.is_file()
    except (OSError, ValueError) as error:  # a name too long, a NUL byte...
        raise URDFError(f"{str(source)[:80]!r} is neither a readable file path nor XML text: {error}") from error
    if not is_file:
        raise URDFError(f"URDF file not found: {path} (expected a path to a .urdf, .xacro, MJCF .xml or .sdf file)")
    try:
        xml = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise URDFError(f"cannot read URDF file {path}: {error}") from error
    if not xml.strip():
        raise URDFError(f"empty URDF file: {path}")
    return UrdfDocument(xml=xml, path=path.resolve())


def _parse(document: UrdfDocument) -> ET.Element:
    """Parse the XML, or raise a URDFError naming the document and the parser's complaint.

    A namespace prefix that the file uses but never declares (``drake:`` and ``xacro:``
    attributes are common) is declared on the root for this parse: urdfdom, and so Pinocchio,
    read such files, and the prefixed elements and attributes are none of the URDF's own.
    """
    try:
        return ET.fromstring(document.xml)
    except (ET.ParseError, ValueError, UnicodeError) as error:
        if isinstance(error, ET.ParseError) and "unbound prefix" in str(error):
            declared = _declare_prefixes(document.xml)
            if declared is not None:
                try:
                    return ET.fromstring(declared)
                except (ET.ParseError, ValueError, UnicodeError) as other:
                    raise URDFError(f"{document.origin} is not valid XML: {other}") from other
        raise URDFError(f"{document.origin} is not valid XML: {error}") from error


_PREFIXED = re.compile(r"(?:<\s*/?|\s)([A-Za-z_][\w.-]*):[A-Za-z_][\w.-]*")
_ROOT_TAG = re.compile(r"<robot(?=[\s/>])")


def _declare_prefixes(xml: str) -> str | None:
    """``xml`` with every namespace prefix it uses declared on its ``<robot>`` element (with a
    placeholder URI), or ``None`` when there is no ``<robot>`` to declare them on."""
    root = _ROOT_TAG.search(xml)
    if root is None:
        return None
    start_tag = xml[root.start() : xml.find(">", root.end()) + 1]
    known = {"xmlns", "xml", "http", "https", "package", "file", *re.findall(r"xmlns:([\w.-]+)\s*=", start_tag)}
    prefixes = sorted(set(_PREFIXED.findall(xml)) - known)
    if not prefixes:
        return None
    declarations = "".join(f' xmlns:{prefix}="urn:feedback-ik:undeclared:{prefix}"' for prefix in prefixes)
    return xml[: root.end()] + declarations + xml[root.end() :]


def _check_xml(document: UrdfDocument) -> ET.Element:
    """Parse the XML and check the kinematic tree (see :mod:`feedback_ik.validation`)."""
    root = _parse(document)
    if root.tag != "robot":
        raise URDFError(f"{document.origin}: the root element is <{root.tag}>, expected <robot>")
    if root.find("link") is None:
        hint = (
            "; it holds xacro macros: load it as a .xacro file, or with xacro_args={} to expand it"
            if _XACRO_ELEMENT.search(document.xml)
            else ""
        )
        raise URDFError(f"{document.origin}: <robot> has no <link>; a URDF needs at least one{hint}")
    validate_urdf(root, document.origin)
    return root


#: The floating bases :func:`build_model` can put at the URDF's root, by their descriptor name.
FLOATING_BASES = ("free-flyer", "planar")

#: URDF joint types that have one coordinate, and those of them Pinocchio can build as mimic joints.
_SCALAR_JOINTS = ("revolute", "continuous", "prismatic")
#: The largest mimic multiplier accepted, in size.
MAX_MIMIC_MULTIPLIER = 1e6
_MIMIC_CAPABLE = ("revolute", "prismatic")

#: A mimic joint read from a URDF: (its name, the joint it follows, multiplier, offset), so that
#: ``q_mimic = multiplier * q_primary + offset``.
MimicJoint = tuple[str, str, float, float]


def floating_base_kind(value: object) -> str | None:
    """Normalise a ``floating_base`` argument.

    Args:
        value: ``False`` or ``None`` (a fixed base), ``True`` or ``"free-flyer"`` (a 6-DOF
            free-flyer root joint, nq = 7, nv = 6) or ``"planar"`` (a planar root joint for
            mobile bases: x, y and heading, nq = 4, nv = 3).

    Returns:
        ``"free-flyer"``, ``"planar"`` or ``None``.

    Raises:
        InvalidParameterError: for any other value.
    """
    if value is None or value is False:
        return None
    if value is True:
        return "free-flyer"
    if isinstance(value, str) and value in FLOATING_BASES:
        return value
    raise InvalidParameterError(
        f"floating_base is {value!r}; expected False (fixed base), True or 'free-flyer' (a free-flyer root "
        "joint) or 'planar' (a planar root joint, for mobile bases)"
    )


def _root_joint(kind: str) -> pin.JointModel:
    return pin.JointModelFreeFlyer() if kind == "free-flyer" else pin.JointModelPlanar()


def _mimic_number(joint: str, mimic: ET.Element, attribute: str, default: float, origin: str) -> float:
    raw = mimic.get(attribute)
    if raw is None:
        return default
    try:
        value = float(raw)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise URDFError(
            f"{origin}: joint {joint!r} <mimic {attribute}={raw!r}>: expected a finite number (default {default:g})"
        )
    if attribute == "multiplier" and abs(value) > MAX_MIMIC_MULTIPLIER:
        raise URDFError(
            f"{origin}: joint {joint!r} <mimic multiplier={raw!r}>: expected a multiplier of at most "
            f"{MAX_MIMIC_MULTIPLIER:g} in size (a larger one turns round-off in its primary into metres)"
        )
    return value


def _mimic_joints(root: ET.Element, origin: str) -> tuple[MimicJoint, ...]:
    found = []
    for joint in root.findall("joint"):
        mimic = joint.find("mimic")
        # A <mimic> on a fixed (or floating, planar) joint moves nothing: not a mimic joint.
        if mimic is None or joint.get("type") not in _SCALAR_JOINTS:
            continue
        name = joint.get("name", "")
        primary = mimic.get("joint")
        if not primary:
            raise URDFError(
                f"{origin}: joint {name!r} has a <mimic> without a joint attribute; expected <mimic joint=...>"
            )
        multiplier = _mimic_number(name, mimic, "multiplier", 1.0, origin)
        offset = _mimic_number(name, mimic, "offset", 0.0, origin)
        found.append((name, primary, multiplier, offset))
    return tuple(found)


def read_mimic_joints(document: UrdfDocument) -> tuple[MimicJoint, ...]:
    """The mimic joints of a URDF, in document order.

    A mimic joint is a revolute, continuous or prismatic joint with a ``<mimic>`` element; its
    value follows ``multiplier * q_primary + offset`` (multiplier 1 and offset 0 when absent).
    A ``<mimic>`` on a fixed joint (as in Talos's grippers) is ignored: it moves nothing.

    Returns:
        ``(mimic name, primary name, multiplier, offset)`` for each mimic joint.

    Raises:
        URDFError: if the XML is malformed, a ``<mimic>`` names no joint or has a multiplier or
            offset that is not a finite number.
    """
    if document.is_mjcf:  # MJCF couples joints by soft <equality> constraints, not mimic joints
        return ()
    return _mimic_joints(_parse(document), document.origin)


def _check_mimic_support(root: ET.Element, mimics: tuple[MimicJoint, ...], origin: str) -> None:
    """Refuse, with a clear message, the mimic joints that Pinocchio cannot build as mimic joints."""
    kinds = {joint.get("name"): joint.get("type") for joint in root.findall("joint")}
    mimicking = {name: primary for name, primary, _, _ in mimics}
    hint = (
        "; load it with mimic=False (on the command line, --no-mimic) to treat the mimic joints as independent joints"
    )
    for name, primary, _, _ in mimics:
        if kinds[name] not in _MIMIC_CAPABLE:
            raise URDFError(
                f"{origin}: mimic joint {name!r} is {kinds[name]}; Pinocchio builds only revolute and prismatic "
                f"joints as mimic joints{hint}"
            )
        if primary in mimicking:
            raise URDFError(
                f"{origin}: joint {name!r} mimics {primary!r}, which itself mimics {mimicking[primary]!r}; "
                f"Pinocchio supports one level of mimic joints (point {name!r} at {mimicking[primary]!r}){hint}"
            )
        if kinds.get(primary) not in _MIMIC_CAPABLE:
            raise URDFError(
                f"{origin}: joint {name!r} mimics {primary!r}, a {kinds.get(primary)} joint; Pinocchio's mimic "
                f"joints need a revolute or prismatic primary joint{hint}"
            )


def build_model(document: UrdfDocument, floating_base: str | None = None, mimic: bool = False) -> pin.Model:
    """Build the Pinocchio kinematic model of a URDF.

    Args:
        document: The URDF, from :func:`read_urdf`.
        floating_base: ``None`` for a fixed base, ``"free-flyer"`` or ``"planar"`` for a root
            joint of that kind (named ``root_joint``) between the world and the URDF's root link.
        mimic: Build the URDF's mimic joints as Pinocchio mimic joints (``JointModelMimic``,
            with no configuration of their own, so ``q_mimic = multiplier * q_primary +
            offset`` holds by construction); ``False`` builds them as independent joints.

    Returns:
        The model, with one joint per movable URDF joint (and the root joint, if any).

    Raises:
        InvalidParameterError: if ``floating_base`` is not one of :data:`FLOATING_BASES`.
        URDFError: if the XML is malformed, Pinocchio rejects the kinematic tree, or (with
            ``mimic``) a mimic joint is of a kind Pinocchio cannot build.
    """
    kind = floating_base_kind(floating_base)
    if document.is_mjcf:
        return build_mjcf_model(document, kind)
    root = _check_xml(document)
    if kind is not None:
        floating = [joint.get("name") for joint in root.findall("joint") if joint.get("type") in ("floating", "planar")]
        if floating:
            raise URDFError(
                f"{document.origin}: floating_base={floating_base!r} adds a root joint, but the URDF already has the "
                f"{'joints' if len(floating) > 1 else 'joint'} {', '.join(map(repr, floating))} of type floating or "
                "planar, so its base moves already; load it without floating_base"
            )
    mimics = _mimic_joints(root, document.origin)
    if mimic:
        _check_mimic_support(root, mimics, document.origin)
    try:
        xml, renamed = _ordered_for_mimics(root, mimics, document)
    except URDFError:
        if mimic:
            raise
        xml, renamed = document.xml, {}  # independent joints build in any order
    try:
        with captured_stderr() as printed:
            if kind is None:
                model = pin.buildModelFromXML(xml, mimic=mimic)
            else:
                model = pin.buildModelFromXML(xml, _root_joint(kind), mimic=mimic)
    except (ValueError, RuntimeError) as error:
        hint = ""
        if mimic and mimics:
            hint = (
                "; its mimic joints were built as Pinocchio mimic joints; mimic=False (on the command line, "
                "--no-mimic) treats them as independent joints"
            )
        raise URDFError(f"Pinocchio could not build a model from {document.origin}: {one_line(error)}{hint}") from error
    _check_parser_reports(printed, document.origin)
    _restore_names(model, renamed)
    if mimic and mimics:
        _limit_primaries_by_their_mimics(model, root, mimics, document.origin)
    return model


_ORDER_PREFIX = "feedback-ik-order-{:04d}-"


def _ordered_for_mimics(
    root: ET.Element, mimics: tuple[MimicJoint, ...], document: UrdfDocument
) -> tuple[str, dict[str, str]]:
    """The URDF text to build, with each primary joint visited before its mimic joints.

    Pinocchio's parser walks the tree depth first and visits a link's child joints in the order
    of their names, and it builds a mimic joint only after its primary. Where a mimic joint's
    branch would come first, the child joints of the link where the two branches part are
    renamed (``feedback-ik-order-0000-<name>``, ...) so that every primary's branch sorts first;
    :func:`_restore_names` gives the model back the URDF's names. Joint order is the same with
    and without ``mimic``.

    Returns:
        The text (the document's own when no joint needs to move) and the new names, by old name.

    Raises:
        URDFError: if a mimic joint is an ancestor of its primary, which no order can build.
    """
    if not mimics:
        return document.xml, {}
    parent_joint: dict[str, ET.Element] = {}  # child link -> the joint above it
    for joint in root.findall("joint"):
        child = joint.find("child")
        if child is not None and child.get("link"):
            parent_joint[child.get("link", "")] = joint
    by_name = {joint.get("name", ""): joint for joint in root.findall("joint")}

    def path_to(name: str) -> list[str]:  # joints from the root down to this one
        path, joint, seen = [], by_name.get(name), set()
        while joint is not None and joint.get("name") not in seen:
            seen.add(joint.get("name"))
            path.append(joint.get("name", ""))
            parent = joint.find("parent")
            joint = parent_joint.get(parent.get("link", "")) if parent is not None else None
        return path[::-1]

    before: dict[str, set[str]] = {}  # a joint -> the sibling joints that must be visited first
    for name, primary, _, _ in mimics:
        if primary not in by_name:
            continue  # _check_mimic_support and Pinocchio name the missing primary
        to_mimic, to_primary = path_to(name), path_to(primary)
        if name in to_primary:
            raise URDFError(
                f"{document.origin}: mimic joint {name!r} is an ancestor of its primary {primary!r}; a mimic joint "
                "is built after its primary, so no joint order can build it; load it with mimic=False (on the "
                "command line, --no-mimic) to treat the mimic joints as independent joints"
            )
        if primary in to_mimic:
            continue  # the primary is above its mimic joint: visited first
        common = 0
        while to_mimic[common] == to_primary[common]:
            common += 1
        before.setdefault(to_mimic[common], set()).add(to_primary[common])
    if all(all(first < name for first in firsts) for name, firsts in before.items()):
        return document.xml, {}
    siblings: dict[str, list[str]] = {}  # parent link -> its child joints
    for joint in root.findall("joint"):
        parent = joint.find("parent")
        siblings.setdefault(parent.get("link", "") if parent is not None else "", []).append(joint.get("name", ""))
    renamed: dict[str, str] = {}
    for names in siblings.values():
        if not any(name in before for name in names):
            continue
        ordered: list[str] = []
        waiting = sorted(names)
        while waiting:
            ready = next((n for n in waiting if not (before.get(n, set()) & set(waiting))), None)
            if ready is None:
                raise URDFError(
                    f"{document.origin}: the mimic joints below the joints {', '.join(map(repr, waiting))} each need "
                    "another's branch built first, which no joint order can do; load it with mimic=False (on the "
                    "command line, --no-mimic)"
                )
            ordered.append(ready)
            waiting.remove(ready)
        renamed.update({name: _ORDER_PREFIX.format(k) + name for k, name in enumerate(ordered)})
    copy = ET.fromstring(ET.tostring(root, encoding="unicode"))  # the caller's tree keeps its names
    for joint in copy.iter("joint"):
        if joint.get("name") in renamed:
            joint.set("name", renamed[joint.get("name", "")])
        mimic_element = joint.find("mimic")
        if mimic_element is not None and mimic_element.get("joint") in renamed:
            mimic_element.set("joint", renamed[mimic_element.get("joint", "")])
    xml = ET.tostring(copy, encoding="unicode")
    return xml, renamed


def _restore_names(model: pin.Model, renamed: dict[str, str]) -> None:
    """Give a model built from :func:`_ordered_for_mimics`'s text the URDF's joint names."""
    if not renamed:
        return
    original = {new: old for old, new in renamed.items()}
    for index, name in enumerate(model.names):
        if name in original:
            model.names[index] = original[name]
    for frame in model.frames:
        if frame.name in original:
            frame.name = original[frame.name]


def _limit_primaries_by_their_mimics(
    model: pin.Model, root: ET.Element, mimics: tuple[MimicJoint, ...], origin: str
) -> None:
    """Keep each mimic joint within its own limits, through its primary: a Pinocchio mimic
    joint has no configuration entry, so its limits would otherwise be ignored. With
    ``q_mimic = k q_primary + o`` and ``q_mimic`` in ``[lo, hi]``, the primary's limits are
    intersected with ``[(lo - o) / k, (hi - o) / k]`` (the ends swapped for ``k < 0``).

    Raises:
        URDFError: if a mimic joint's limits and its primary's leave no configuration.
    """
    limits = {
        joint.get("name"): joint.find("limit") for joint in root.findall("joint") if joint.get("type") != "continuous"
    }
    lower, upper = np.array(model.lowerPositionLimit), np.array(model.upperPositionLimit)
    for name, primary, multiplier, offset in mimics:
        element = limits.get(name)
        if element is None or not model.existJointName(primary):
            continue
        try:
            low, high = (float(element.get(bound, "0")) for bound in ("lower", "upper"))
        except ValueError:
            continue  # the URDF's validation names a limit that is not a number
        index = model.joints[model.getJointId(primary)].idx_q
        if multiplier == 0.0:
            if not low <= offset <= high:
                raise URDFError(
                    f"{origin}: mimic joint {name!r} is held at its offset {offset:g} (multiplier 0), outside its "
                    f"limits [{low:g}, {high:g}]"
                )
            continue
        ends = sorted(((low - offset) / multiplier, (high - offset) / multiplier))
        lower[index], upper[index] = max(lower[index], ends[0]), min(upper[index], ends[1])
        if lower[index] > upper[index]:
            raise URDFError(
                f"{origin}: mimic joint {name!r} (limits [{low:g}, {high:g}]) follows {multiplier:g} * {primary!r} + "
                f"{offset:g}, which no value of {primary!r} within its own limits keeps within them"
            )
    model.lowerPositionLimit, model.upperPositionLimit = lower, upper


def reference_configuration(model: pin.Model, srdf: Path, name: str) -> np.ndarray:
    """A named reference configuration (``<group_state>``) of an SRDF, for ``model``.

    Joints the SRDF does not list keep their neutral value.

    Args:
        model: The model the SRDF describes (its joint names are matched).
        srdf: The SRDF file.
        name: The group state, such as ``"half_sitting"``.

    Returns:
        A configuration of size ``model.nq``.

    Raises:
        URDFError: if the SRDF cannot be read or has no group state of that name (the message
            lists those it has).
    """
    if not _is_file(srdf):
        raise URDFError(f"SRDF file not found: {srdf} (expected the SRDF that holds reference posture {name!r})")
    copy = pin.Model(model)
    try:
        pin.loadReferenceConfigurations(copy, str(srdf), False)
    except (ValueError, RuntimeError) as error:
        raise URDFError(f"cannot read the reference configurations of SRDF {srdf}: {error}") from error
    names = [entry.key() for entry in copy.referenceConfigurations]
    if name not in names:
        raise URDFError(unknown_name_message("reference posture", name, names) + f" (in the <group_state>s of {srdf})")
    return np.array(copy.referenceConfigurations[name], dtype=float)


_PACKAGE_URI = re.compile(r"^package://([^/]+)/(.+)$")


def default_package_dirs(document: UrdfDocument) -> list[Path]:
    """Folders in which ``package://NAME/...`` mesh URIs are looked up, in order.

    The share folder of example-robot-data (which holds ``example-robot-data/``), then the
    folders of ``$ROS_PACKAGE_PATH``, then the URDF's own folder and its ancestors, so that
    a ROS-style ``<pkg>/urdf/robot.urdf`` finds ``package://<pkg>/meshes/...``.
    """
    folders = list(mesh_package_dirs())
    folders += [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    if document.path is not None:
        folders += list(document.path.parents)[:4]
    return folders


def resolve_mesh_uri(uri: str, package_dirs: list[Path], base: Path | None = None) -> Path | None:
    """The file a mesh URI names, or ``None`` if no such file exists.

    Args:
        uri: ``package://NAME/rest``, ``file://path`` or a plain path (relative to ``base``).
        package_dirs: Folders that may hold the package ``NAME``.
        base: The URDF's folder, for relative paths.
    """
    match = _PACKAGE_URI.match(uri)
    if match:
        package, rest = match.groups()
        for folder in package_dirs:
            candidate = folder / package / rest
            if _is_file(candidate):
                return candidate
        return None
    path = Path(uri[len("file://") :] if uri.startswith("file://") else uri)
    if not path.is_absolute() and base is not None:
        path = base / path
    return path if _is_file(path) else None


def _is_file(path: Path) -> bool:
    """``path.is_file()``, false for names the system cannot even look up (too long, NUL)."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def mesh_uris(document: UrdfDocument, element: str | None = None) -> list[str]:
    """Every ``<mesh filename>`` of the URDF, in document order; with ``element``
    (``"visual"`` or ``"collision"``), those of that element only. An MJCF model's meshes are
    Pinocchio's MJCF parser's to find: none are listed."""
    if document.is_mjcf:
        return []
    root = _parse(document)
    holders = [root] if element is None else list(root.iter(element))
    return [mesh.get("filename", "") for holder in holders for mesh in holder.iter("mesh")]


def warn_missing_meshes(document: UrdfDocument, package_dirs: list[Path]) -> list[str]:
    """Warn (:class:`~feedback_ik.exceptions.FeedbackIKWarning`) about each mesh file that
    cannot be found; the kinematics do not need them. Returns the missing URIs."""
    base = document.path.parent if document.path is not None else None
    missing = [uri for uri in mesh_uris(document) if resolve_mesh_uri(uri, package_dirs, base) is None]
    searched = ", ".join(map(str, package_dirs)) or "nothing"
    for uri in missing:
        warnings.warn(
            FeedbackIKWarning(
                f"{document.origin}: mesh {uri!r} not found (searched {searched}); "
                "the kinematics load, the visual model will not"
            ),
            stacklevel=3,
        )
    return missing


def build_visual_model(
    model: pin.Model,
    document: UrdfDocument,
    package_dirs: list[Path],
    kind: pin.GeometryType = pin.GeometryType.VISUAL,
) -> pin.GeometryModel:
    """The visual geometry of a URDF (or with ``kind`` COLLISION its collision geometry), for
    the model built from that same URDF.

    Raises:
        URDFError: if a mesh file cannot be found; the message names the URI and the
            folders searched.
    """
    if document.is_mjcf:
        return build_mjcf_geometry(model, document, kind)
    base = document.path.parent if document.path is not None else None
    element = "visual" if kind == pin.GeometryType.VISUAL else "collision"
    for uri in mesh_uris(document, element):
        if resolve_mesh_uri(uri, package_dirs, base) is None:
            raise URDFError(
                f"{document.origin}: mesh {uri!r} not found; searched {', '.join(map(str, package_dirs)) or 'nothing'}"
            )
    try:
        with captured_stderr() as printed:
            geometry = pin.buildGeomFromUrdfString(
                model, document.xml, kind, package_dirs=[str(d) for d in package_dirs]
            )
    except (ValueError, RuntimeError) as error:
        what = "visual" if kind == pin.GeometryType.VISUAL else "collision"
        raise URDFError(
            f"Pinocchio could not build the {what} model of {document.origin}: {one_line(error)}"
        ) from error
    _check_parser_reports(printed, document.origin)
    return geometry


def _check_parser_reports(printed: NativeOutput, origin: str) -> None:
    """Refuse what urdfdom reported as an error (it goes on without the element: a mass of
    ``"abc"`` loads a link of zero mass), and pass its warnings on, one line each."""
    if printed.errors:
        raise URDFError(f"{origin}: urdfdom could not parse it: {printed.error_text()}")
    for message in dict.fromkeys(printed.warnings):
        warnings.warn(f"{origin}: urdfdom: {message}", FeedbackIKWarning, stacklevel=3)
