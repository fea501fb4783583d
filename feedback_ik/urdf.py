"""Read a URDF, given as a file path or as an XML string, into a Pinocchio model."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import pinocchio as pin

from .exceptions import URDFError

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

    A string that starts with ``<`` (after white space) is taken as XML; anything else is a
    file path.

    Args:
        source: A path to a ``.urdf`` file, or the URDF's XML text.

    Returns:
        The document.

    Raises:
        URDFError: if the file does not exist or cannot be read, or the text is empty.
    """
    if isinstance(source, str) and source.lstrip().startswith("<"):
        return UrdfDocument(xml=source, path=None)
    if isinstance(source, str) and not source.strip():
        raise URDFError("empty URDF: expected a file path or the URDF's XML text, got ''")
    path = Path(source)
    if not path.is_file():
        raise URDFError(f"URDF file not found: {path} (expected a path to a .urdf file)")
    try:
        xml = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise URDFError(f"cannot read URDF file {path}: {error}") from error
    if not xml.strip():
        raise URDFError(f"empty URDF file: {path}")
    return UrdfDocument(xml=xml, path=path.resolve())


def _check_xml(document: UrdfDocument) -> ET.Element:
    """Parse the XML and check that it has a ``<robot>`` root with links."""
    try:
        root = ET.fromstring(document.xml)
    except ET.ParseError as error:
        raise URDFError(f"{document.origin} is not valid XML: {error}") from error
    if root.tag != "robot":
        raise URDFError(f"{document.origin}: the root element is <{root.tag}>, expected <robot>")
    if root.find("link") is None:
        raise URDFError(f"{document.origin}: <robot> has no <link>; a URDF needs at least one")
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
