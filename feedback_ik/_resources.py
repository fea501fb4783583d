"""Where the project's data lives: its own URDFs and descriptors, and example-robot-data."""

from __future__ import annotations

import os
import site
import sys
from functools import cache
from pathlib import Path

from .exceptions import FeedbackIKError

_PACKAGE_DIR = Path(__file__).resolve().parent

#: Environment variable that points at an example-robot-data share folder (the folder that
#: holds ``robots/``), for installs where the wheel is not in ``site-packages``.
ROBOT_DATA_ENV = "FEEDBACK_IK_ROBOT_DATA"


def _project_dir(name: str) -> Path:
    """Find one of the project's data folders (``urdf`` or ``robots``).

    A wheel carries them inside the package, under ``feedback_ik/_data/``; a source checkout
    or an editable install has them at the repository root, beside the package.
    """
    for candidate in (_PACKAGE_DIR / "_data" / name, _PACKAGE_DIR.parent / name):
        if candidate.is_dir():
            return candidate
    raise FeedbackIKError(
        f"feedback-ik's {name!r} data folder is missing: looked in {_PACKAGE_DIR / '_data'} "
        f"and {_PACKAGE_DIR.parent}. Reinstall the package."
    )


def urdf_dir() -> Path:
    """The folder of URDFs that the project ships (``urdf/``)."""
    return _project_dir("urdf")


def descriptor_dir() -> Path:
    """The folder of robot descriptors (``robots/``)."""
    return _project_dir("robots")


@cache
def example_robot_data_dir() -> Path:
    """The ``share/example-robot-data`` folder of the installed example-robot-data wheel.

    The wheel ships data only, with no Python loader, under
    ``<site-packages>/cmeel.prefix/share/example-robot-data``. ``$FEEDBACK_IK_ROBOT_DATA``
    overrides the search.

    Raises:
        FeedbackIKError: if no such folder exists.
    """
    override = os.environ.get(ROBOT_DATA_ENV)
    if override:
        path = Path(override)
        if (path / "robots").is_dir():
            return path
        raise FeedbackIKError(
            f"${ROBOT_DATA_ENV}={override!r} has no 'robots' folder; it should point at the "
            "share/example-robot-data folder of example-robot-data."
        )
    roots = [*site.getsitepackages(), site.getusersitepackages(), *sys.path]
    for root in roots:
        path = Path(root) / "cmeel.prefix" / "share" / "example-robot-data"
        if (path / "robots").is_dir():
            return path
    raise FeedbackIKError(
        "example-robot-data is not installed: no cmeel.prefix/share/example-robot-data in "
        f"{roots}. Install it with `pip install example-robot-data`, or set ${ROBOT_DATA_ENV}."
    )


def mesh_package_dirs() -> list[Path]:
    """Folders that resolve the ``package://example-robot-data/...`` mesh URIs."""
    try:
        return [example_robot_data_dir().parent]
    except FeedbackIKError:
        return []
