"""Read a URDF, given as a file path or as an XML string, into a Pinocchio model."""

from __future__ import annotations

import os
import re
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import pinocchio as pin

from ._resources import mesh_package_dirs
from .exceptions import FeedbackIKWarning, URDFError
from .validation import validate_urdf

UrdfSource = str | os.PathLike[str]


@dataclass(frozen=True)
class UrdfDocument:
    """A URDF's text and, when it came from a file, where that file is.

    Attributes:
        xml: The URDF text.
        path: The file it was read from, or ``None`` for a string.
    """

    xml: str
    path: Path | None

    @property
    def origin(self) -> str:
        """A short name of where the URDF came from, for error messages."""
        return str(self.path) if self.path is not None else "<URDF string>"


def read_urdf(source: UrdfSource) -> UrdfDocument:
    """Read a URDF from a path or from its XML text.

    A string that holds a ``<`` is taken as XML text (a leading byte-order mark and white
    space are dropped); anything else is a file path.

    Args:
        source: A path to a ``.urdf`` file, or the URDF's XML text.

    Returns:
        The document.

    Raises:
        URDFError: if the file does not exist or cannot be read, or the text is empty.
    """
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
        raise URDFError(f"URDF file not found: {path} (expected a path to a .urdf file)")
    try:
        xml = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise URDFError(f"cannot read URDF file {path}: {error}") from error
    if not xml.strip():
        raise URDFError(f"empty URDF file: {path}")
    return UrdfDocument(xml=xml, path=path.resolve())


def _parse(document: UrdfDocument) -> ET.Element:
    """Parse the XML, or raise a URDFError naming the document and the parser's complaint."""
    try:
        return ET.fromstring(document.xml)
    except (ET.ParseError, ValueError, UnicodeError) as error:
        raise URDFError(f"{document.origin} is not valid XML: {error}") from error


def _check_xml(document: UrdfDocument) -> ET.Element:
    """Parse the XML and check the kinematic tree (see :mod:`feedback_ik.validation`)."""
    root = _parse(document)
    if root.tag != "robot":
        raise URDFError(f"{document.origin}: the root element is <{root.tag}>, expected <robot>")
    if root.find("link") is None:
        raise URDFError(f"{document.origin}: <robot> has no <link>; a URDF needs at least one")
    validate_urdf(root, document.origin)
    return root


def build_model(document: UrdfDocument) -> pin.Model:
    """Build the Pinocchio kinematic model of a URDF.

    Args:
        document: The URDF, from :func:`read_urdf`.

    Returns:
        The model, with one joint per movable URDF joint.

    Raises:
        URDFError: if the XML is malformed or Pinocchio rejects the kinematic tree.
    """
    _check_xml(document)
    try:
        return pin.buildModelFromXML(document.xml)
    except (ValueError, RuntimeError) as error:
        raise URDFError(f"Pinocchio could not build a model from {document.origin}: {error}") from error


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


def mesh_uris(document: UrdfDocument) -> list[str]:
    """Every ``<mesh filename>`` of the URDF, in document order."""
    return [mesh.get("filename", "") for mesh in _parse(document).iter("mesh")]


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


def build_visual_model(model: pin.Model, document: UrdfDocument, package_dirs: list[Path]) -> pin.GeometryModel:
    """The visual geometry of a URDF, for the model built from that same URDF.

    Raises:
        URDFError: if a mesh file cannot be found; the message names the URI and the
            folders searched.
    """
    base = document.path.parent if document.path is not None else None
    for uri in mesh_uris(document):
        if resolve_mesh_uri(uri, package_dirs, base) is None:
            raise URDFError(
                f"{document.origin}: mesh {uri!r} not found; searched {', '.join(map(str, package_dirs)) or 'nothing'}"
            )
    try:
        return pin.buildGeomFromUrdfString(
            model, document.xml, pin.GeometryType.VISUAL, package_dirs=[str(d) for d in package_dirs]
        )
    except (ValueError, RuntimeError) as error:
        raise URDFError(f"Pinocchio could not build the visual model of {document.origin}: {error}") from error
