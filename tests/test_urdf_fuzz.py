"""A bounded-time fuzz of the URDF loader.

Hypothesis starts from two valid files, this project's ``urdf/scara.urdf`` and the UR5 of
example-robot-data, and applies one to three random mutations: delete, duplicate or
re-attribute an element (an attribute set to ``""``, ``nan``, ``inf``, ``1e400``, ``-1``,
``abc``, a joint type, a random list of numbers, a very long name...), rename a link or
joint reference, truncate the text, insert, delete or swap characters. Then
:func:`feedback_ik.load_urdf` on the mutated text must either

* raise a :class:`~feedback_ik.FeedbackIKError` (URDFError, FrameNotFoundError,
  JointLimitError, ...), never any other exception, nor crash the interpreter; or
* load a model with finite joint placements and frame placements, finite limits
  ``lower <= upper`` on every revolute and prismatic joint, finite forward kinematics at the
  home configuration, and no dead joint (every joint's Jacobian column has a unit axis).

Everything runs in this process (no subprocess): a Pinocchio crash takes the test run down,
which is itself the failure. Mutations that exposed defects are pinned below as explicit
cases, with their minimal inputs.

Hypothesis runs derandomized (a fixed seed), without an example database and with a
bounded number of examples (about 10 s on two cores). Set ``FEEDBACK_IK_LONG_TESTS=1`` for a
run with ten times the examples::

    FEEDBACK_IK_LONG_TESTS=1 python -m pytest tests/test_urdf_fuzz.py
"""

from __future__ import annotations

import copy
import functools
import os
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, note, settings
from hypothesis import strategies as st

import feedback_ik
from feedback_ik import FeedbackIKError, FeedbackIKWarning, Robot
from feedback_ik.robots import robot_descriptor

LONG_TESTS = os.environ.get("FEEDBACK_IK_LONG_TESTS") == "1"


def examples(count: int) -> int:
    """The number of hypothesis examples: ``count``, or ten times it for a long run."""
    return 10 * count if LONG_TESTS else count


SOURCES = ("scara", "ur5")


@functools.cache
def source_text(name: str) -> str:
    """The URDF text of a stock robot: ``urdf/scara.urdf`` or the UR5 of example-robot-data."""
    return robot_descriptor(name).urdf_path.read_text(encoding="utf-8")


# -- the loader's contract -----------------------------------------------------------------


def load_or_refuse(text: str) -> Robot | None:
    """Load a URDF text; ``None`` if it is refused with a FeedbackIKError. Any other exception
    propagates, and fails the test with its own type and traceback."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeedbackIKWarning)  # missing meshes: usable, as documented
        try:
            return feedback_ik.load_urdf(text)
        except FeedbackIKError:
            return None


def check_model(robot: Robot) -> None:
    """What a loaded model must satisfy: finite kinematics, finite limits, no dead joint."""
    model = robot.model
    for index, placement in enumerate(model.jointPlacements):
        assert np.all(np.isfinite(placement.homogeneous)), f"joint {model.names[index]!r} placement {placement}"
    for frame in model.frames:
        assert np.all(np.isfinite(frame.placement.homogeneous)), f"frame {frame.name!r} placement {frame.placement}"
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    for joint, name in zip(model.joints[1:], model.names[1:], strict=True):
        if joint.nq == joint.nv:  # revolute and prismatic joints: the URDF gives their limits
            span = slice(joint.idx_q, joint.idx_q + joint.nq)
            assert np.all(np.isfinite(lower[span]) & np.isfinite(upper[span])), f"joint {name!r} limits"
            assert np.all(lower[span] <= upper[span]), f"joint {name!r}: lower {lower[span]} > upper {upper[span]}"
    assert np.all(np.isfinite(robot.home))
    assert robot.check_configuration(robot.home) is not None

    data = model.createData()
    jacobians = pin.computeJointJacobians(model, data, robot.home)
    assert all(np.all(np.isfinite(placement.homogeneous)) for placement in data.oMi)
    assert np.all(np.isfinite(jacobians))
    # A revolute joint's column holds its unit axis (angular part), a prismatic joint's its
    # unit direction: a column of norm below 1 is a joint that moves nothing, or too little.
    for joint, name in zip(model.joints[1:], model.names[1:], strict=True):
        columns = jacobians[:, joint.idx_v : joint.idx_v + joint.nv]
        norms = np.linalg.norm(columns, axis=0)
        assert np.all(norms >= 1.0 - 1e-9), f"joint {name!r} ({joint.shortname()}) moves nothing: {columns.T}"
    assert np.all(np.isfinite(robot.transform_frame_to_world(robot.home).homogeneous))


def check_loader(text: str) -> Robot | None:
    """Load or refuse; check what loads. Returns the robot, or ``None`` if it was refused."""
    robot = load_or_refuse(text)
    if robot is not None:
        check_model(robot)
    return robot


# -- mutations -----------------------------------------------------------------------------

#: Attribute values that a URDF parser should refuse or survive.
SPECIAL_VALUES = (
    "",
    " ",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e400",
    "-1e400",
    "-1",
    "0",
    "-0",
    "1",
    "abc",
    "0 0 0",
    "0 0",
    "1 0 0",
    "0 0 0 0",
    "nan 0 0",
    "0,0,0",
    "1e-320",
    "1e200",
    "1e200 1e200 1e200",
    "0x10",
    "1_0",
    "\u0661",  # ARABIC-INDIC DIGIT ONE: Python's float() reads it as 1.0
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
    "world",
    "base_link",
    "tool",
    "package://nowhere/mesh.stl",
    "x" * 300,
)

#: Attribute names a mutation may add, beside the element's own.
ATTRIBUTE_NAMES = (
    "name",
    "type",
    "link",
    "joint",
    "xyz",
    "rpy",
    "lower",
    "upper",
    "effort",
    "velocity",
    "value",
    "filename",
    "scale",
    "size",
    "radius",
    "length",
    "multiplier",
    "offset",
)

number = st.floats(allow_subnormal=True) | st.integers(-(10**6), 10**6)
number_lists = st.lists(number, min_size=1, max_size=4).map(lambda values: " ".join(repr(v) for v in values))
attribute_values = st.sampled_from(SPECIAL_VALUES) | number_lists

#: Characters to insert: XML syntax, controls, a byte-order mark, non-ASCII digits, a lone
#: surrogate (a Python str may hold one), and anything else.
SPECIAL_CHARACTERS = "<>&\"'/=?! \n\t\x00\x01\x0b\ufeff\u0661\u2028\ud800.-+e0x"
characters = st.lists(st.sampled_from(SPECIAL_CHARACTERS) | st.characters(), min_size=1, max_size=3).map("".join)

Mutation = Callable[[st.DrawFn, str, list[str]], str]


def describe(element: ET.Element) -> str:
    name = element.get("name") or element.get("link") or element.get("joint")
    return f"<{element.tag}{'' if name is None else f' {name!r}'}>"


def structural(mutation: Callable[[st.DrawFn, ET.Element, list[str]], None]) -> Mutation:
    """A mutation of the element tree; on text that is no longer XML, a character insertion."""

    def apply(draw: st.DrawFn, text: str, log: list[str]) -> str:
        try:
            root = ET.fromstring(text)
        except (ET.ParseError, UnicodeError):
            return insert_characters(draw, text, log)
        mutation(draw, root, log)
        return ET.tostring(root, encoding="unicode")

    apply.__name__ = mutation.__name__
    return apply


def child_of(draw: st.DrawFn, root: ET.Element) -> tuple[ET.Element, ET.Element] | None:
    pairs = [(parent, child) for parent in root.iter() for child in parent]
    return draw(st.sampled_from(pairs)) if pairs else None


@structural
def delete_element(draw: st.DrawFn, root: ET.Element, log: list[str]) -> None:
    pair = child_of(draw, root)
    if pair is not None:
        parent, child = pair
        parent.remove(child)
        log.append(f"delete {describe(child)} from {describe(parent)}")


@structural
def duplicate_element(draw: st.DrawFn, root: ET.Element, log: list[str]) -> None:
    pair = child_of(draw, root)
    if pair is not None:
        parent, child = pair
        parent.insert(list(parent).index(child) + 1, copy.deepcopy(child))
        log.append(f"duplicate {describe(child)} in {describe(parent)}")


@structural
def set_attribute(draw: st.DrawFn, root: ET.Element, log: list[str]) -> None:
    element = draw(st.sampled_from(list(root.iter())))
    attribute = draw(st.sampled_from(sorted(element.attrib) + [a for a in ATTRIBUTE_NAMES if a not in element.attrib]))
    value = draw(attribute_values)
    log.append(f"set {describe(element)} {attribute}={value!r} (was {element.get(attribute)!r})")
    element.set(attribute, value)


@structural
def delete_attribute(draw: st.DrawFn, root: ET.Element, log: list[str]) -> None:
    candidates = [element for element in root.iter() if element.attrib]
    if candidates:
        element = draw(st.sampled_from(candidates))
        attribute = draw(st.sampled_from(sorted(element.attrib)))
        log.append(f"delete {describe(element)} attribute {attribute}={element.get(attribute)!r}")
        del element.attrib[attribute]


#: Elements a mutation may insert, and the attributes each may get.
NEW_ELEMENTS = {
    "axis": ("xyz",),
    "origin": ("xyz", "rpy"),
    "limit": ("lower", "upper", "effort", "velocity"),
    "mimic": ("joint", "multiplier", "offset"),
    "parent": ("link",),
    "child": ("link",),
    "joint": ("name", "type"),
    "link": ("name",),
}


@structural
def insert_element(draw: st.DrawFn, root: ET.Element, log: list[str]) -> None:
    """Insert a new URDF element, with some of its attributes, anywhere in the tree."""
    parent = draw(st.sampled_from(list(root.iter())))
    tag = draw(st.sampled_from(sorted(NEW_ELEMENTS)))
    names = sorted({element.get("name", "") for element in root.iter() if element.tag in ("link", "joint")})
    attributes = {}
    for attribute in NEW_ELEMENTS[tag]:
        if draw(st.booleans()):
            reference = attribute in ("link", "joint", "name") and names and draw(st.booleans())
            attributes[attribute] = draw(st.sampled_from(names)) if reference else draw(attribute_values)
    element = ET.Element(tag, attributes)
    parent.insert(draw(st.integers(0, len(parent))), element)
    log.append(f"insert {ET.tostring(element, encoding='unicode')!r} into {describe(parent)}")


@structural
def rename_reference(draw: st.DrawFn, root: ET.Element, log: list[str]) -> None:
    """Rename a link or a joint, or point a parent, child or mimic at another name."""
    references = [
        (element, attribute)
        for element in root.iter()
        for attribute in ("name", "link", "joint")
        if attribute in element.attrib and (attribute != "name" or element.tag in ("link", "joint"))
    ]
    if not references:
        return
    names = {element.get("name", "") for element in root.iter() if element.tag in ("link", "joint")}
    element, attribute = draw(st.sampled_from(references))
    value = draw(st.sampled_from(sorted(names | {"", "ghost", "world", "tool"})) | st.text(max_size=4))
    log.append(f"rename {describe(element)} {attribute}={element.get(attribute)!r} to {value!r}")
    element.set(attribute, value)


def truncate(draw: st.DrawFn, text: str, log: list[str]) -> str:
    position = draw(st.integers(0, len(text)))
    log.append(f"truncate at {position} of {len(text)}: ...{text[max(0, position - 30) : position]!r}")
    return text[:position]


def insert_characters(draw: st.DrawFn, text: str, log: list[str]) -> str:
    position = draw(st.integers(0, len(text)))
    inserted = draw(characters)
    log.append(f"insert {inserted!r} at {position}: {text[max(0, position - 20) : position]!r} + ...")
    return text[:position] + inserted + text[position:]


def delete_characters(draw: st.DrawFn, text: str, log: list[str]) -> str:
    if not text:
        return text
    position = draw(st.integers(0, len(text) - 1))
    count = draw(st.integers(1, 8))
    log.append(f"delete {text[position : position + count]!r} at {position}")
    return text[:position] + text[position + count :]


def swap_characters(draw: st.DrawFn, text: str, log: list[str]) -> str:
    if len(text) < 2:
        return text
    position = draw(st.integers(0, len(text) - 2))
    log.append(f"swap {text[position : position + 2]!r} at {position}")
    return text[:position] + text[position + 1] + text[position] + text[position + 2 :]


MUTATIONS: tuple[Mutation, ...] = (
    delete_element,
    duplicate_element,
    set_attribute,
    delete_attribute,
    insert_element,
    rename_reference,
    truncate,
    insert_characters,
    delete_characters,
    swap_characters,
)


@st.composite
def mutated_urdfs(draw: st.DrawFn) -> str:
    source = draw(st.sampled_from(SOURCES))
    text = source_text(source)
    log = [f"from {source}"]
    for _ in range(draw(st.integers(1, 3))):
        mutation = draw(st.sampled_from(MUTATIONS))
        text = mutation(draw, text, log)
    note("\n".join(log))
    return text


# -- tests ---------------------------------------------------------------------------------


@pytest.mark.parametrize("source", SOURCES)
def test_sources_load(source):
    robot = load_or_refuse(source_text(source))
    assert robot is not None
    check_model(robot)


@pytest.mark.parametrize("source", SOURCES)
def test_element_tree_round_trip_loads_the_same_model(source):
    """With no mutation, the element tree written back loads the same model."""
    text = ET.tostring(ET.fromstring(source_text(source)), encoding="unicode")
    robot = load_or_refuse(text)
    assert robot is not None
    assert robot.joint_names == load_or_refuse(source_text(source)).joint_names


@settings(max_examples=examples(3000), derandomize=True, database=None, deadline=None, print_blob=False)
@given(text=mutated_urdfs())
def test_mutated_urdf_loads_or_raises_a_feedback_ik_error(text):
    robot = check_loader(text)
    note("refused with a FeedbackIKError" if robot is None else f"loaded: {robot.joint_names}")


def replace_once(source: str, old: str, new: str) -> str:
    text = source_text(source)
    assert text.count(old) >= 1, f"{old!r} not in {source}"
    return text.replace(old, new, 1)


#: Minimal mutations found by the fuzz above, each a defect of the loader.
KNOWN_MUTATIONS = {
    # Text that does not start with "<" is taken as a file path; past 255 bytes, Path.is_file
    # raises OSError(ENAMETOOLONG) instead of answering False.
    "character-before-xml": lambda: "x" + source_text("scara"),
    "byte-order-mark": lambda: "\ufeff" + source_text("scara"),
    "long-text": lambda: "x" * 256,
    # A mesh path with a component of more than 255 bytes: the same OSError, from the
    # missing-mesh check.
    "long-mesh-filename": lambda: replace_once(
        "ur5",
        'filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/base.dae"',
        'filename="' + "x" * 256 + '"',
    ),
    # A lone surrogate: ElementTree raises UnicodeEncodeError.
    "lone-surrogate": lambda: replace_once("scara", '<robot name="scara">', '<robot name="scara\ud800">'),
    # An <axis> without xyz: the check takes the URDF default (1, 0, 0), urdfdom a zero
    # vector, and the joint moves nothing.
    "axis-without-xyz": lambda: replace_once("scara", '<axis xyz="0 0 1"/>', "<axis/>"),
    # A finite axis whose squared norm overflows: Pinocchio normalizes it to zero, and the
    # joint moves nothing.
    "huge-axis": lambda: replace_once("scara", '<axis xyz="0 0 1"/>', '<axis xyz="0 0 1e155"/>'),
}


@pytest.mark.parametrize("case", KNOWN_MUTATIONS)
def test_known_mutation_loads_or_raises_a_feedback_ik_error(case):
    check_loader(KNOWN_MUTATIONS[case]())
