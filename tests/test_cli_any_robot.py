"""The command line on any robot: a URDF by path, its end-effector frame and home, waypoint
files, the one-call solve and the inspection of a model."""

from __future__ import annotations

import json
import re
import warnings

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik.cli import main
from feedback_ik.robots import robot_descriptor

UR5_URDF = str(robot_descriptor("ur5").urdf_path)


def run(argv, capsys):
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_inspect_lists_joints_frames_and_a_suggested_end_effector(capsys) -> None:
    code, out, _ = run(["inspect", UR5_URDF, "--json"], capsys)
    listing = json.loads(out)
    assert code == 0 and listing["nv"] == 6 and len(listing["joints"]) == 6
    assert listing["joints"][0]["name"] == "shoulder_pan_joint" and listing["joints"][0]["type"] == "RZ"
    assert "tool0" in listing["frames"]
    assert listing["end_effector"] in ("tool0", "wrist_3_link", "ee_link")
    code, out, _ = run(["inspect", "ur5"], capsys)
    assert code == 0 and "suggested end effector: tool0" in out


def test_track_takes_a_urdf_path_a_frame_and_a_home(capsys) -> None:
    home = fik.load_robot("ur5").home
    argv = ["track", "--robot", UR5_URDF, "--frame", "tool0", "--home", ",".join(map(str, home))]
    code, out, err = run([*argv, "--duration", "0.5", "--json"], capsys)
    summary = json.loads(out)
    assert code == 0, err
    assert summary["task"] == "pose" and summary["steps"] == 501
    assert max(summary["position_iae"].values()) < 1e-5


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--robot", "no/such/arm.urdf"], r"no such URDF file"),
        (["--robot", UR5_URDF, "--frame", "nose"], r"frame 'nose'"),
        (["--robot", UR5_URDF, "--home", "0,0,0"], r"--home must be 6 numbers, got 3"),
        (["--robot", UR5_URDF, "--home", "a,b,c,d,e,f"], r"--home must be numbers separated by commas"),
        (["--robot", UR5_URDF, "--home", "9,0,0,0,0,0"], r"outside the joint limits"),
        (["--trajectory", "spiral"], r"neither one of paper, paper-reachable, circle nor a \.csv or \.npz"),
        (["--trajectory", "missing.csv"], r"no such file"),
        (["--robot", "ur5", "--no-mimic"], r"--no-mimic applies to a URDF path"),
    ],
)
def test_track_refuses_what_it_cannot_honour(argv, message, capsys) -> None:
    code, _, err = run(["track", *argv], capsys)
    assert code == 2
    assert __import__("re").search(message, err), err


@pytest.mark.parametrize("path", ["no/such/arm.urdf", "no/such/arm.xacro"])
def test_inspect_names_its_own_argument_for_a_missing_file(path: str, capsys) -> None:
    """inspect's error named --robot, a flag inspect does not take (and a missing .xacro was
    looked up as a stock robot's name)."""
    code, _, err = run(["inspect", path], capsys)
    assert code == 2 and err.strip() == f"feedback-ik: error: inspect {path}: no such URDF file"


ROMEO_URDF = str(robot_descriptor("ur5").urdf_path.parents[2] / "romeo_description/urdf/romeo.urdf")


def test_mimic_joints_that_sort_before_their_primary_load_and_track(capsys) -> None:
    """Romeo's finger joints mimic LHand, which Pinocchio's parser visits after some of them (a
    link's child joints go in the order of their names): refused before, it now loads with its
    22 mimic joints and tracks, the fingers' rules held."""
    code, out, err = run(["inspect", ROMEO_URDF, "--json"], capsys)
    listing = json.loads(out)
    assert code == 0, err
    # The hand's fingers branch off the wrist: the suggestion is a gripper frame, not a finger.
    assert listing["end_effector"] in ("l_gripper", "r_gripper", "l_wrist", "r_wrist")
    code, out, err = run(["track", "--robot", ROMEO_URDF, "--duration", "0.5", "--json"], capsys)
    assert code == 0 and "Warning" not in err, err
    assert max(json.loads(out)["position_iae"].values()) < 1e-4
    robot = fik.load_urdf(ROMEO_URDF)
    assert len(robot.mimic_joints) == 22
    rng = np.random.default_rng(5)
    for q in [robot.home] + [robot.random_configuration(rng) for _ in range(10)]:
        values = robot.joint_values(q)
        for mimic, primary, multiplier, offset in robot.mimic_joints:
            assert abs(values[mimic] - (multiplier * values[primary] + offset)) <= 1e-12


def waypoint_rows(robot: fik.Robot, count: int = 6) -> tuple[np.ndarray, list[pin.SE3]]:
    start = robot.transform_frame_to_world(robot.home)
    times = np.linspace(0.0, 0.5, count)
    poses = [
        start * pin.SE3(pin.exp3(np.array([0.0, 0.0, 0.2 * t])), np.array([0.05 * t, 0.02 * t, 0.0])) for t in times
    ]
    return times, poses


@pytest.mark.parametrize("layout", ["position", "position_yaw", "pose"])
@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_track_reads_waypoint_files(layout: str, suffix: str, tmp_path, capsys) -> None:
    robot = fik.load_robot("ur5")
    times, poses = waypoint_rows(robot)
    columns = {
        "position": [pose.translation for pose in poses],
        "position_yaw": [
            np.append(pose.translation, np.arctan2(pose.rotation[1, 0], pose.rotation[0, 0])) for pose in poses
        ],
        "pose": [pin.SE3ToXYZQUAT(pose) for pose in poses],
    }[layout]
    values = np.array(columns)
    path = tmp_path / f"path{suffix}"
    if suffix == ".csv":
        header = {"position": "t,x,y,z", "position_yaw": "t,x,y,z,yaw", "pose": "t,x,y,z,qx,qy,qz,qw"}[layout]
        rows = "\n".join(",".join(repr(float(v)) for v in (t, *row)) for t, row in zip(times, values, strict=True))
        path.write_text(header + "\n" + rows + "\n", encoding="utf-8")
    else:
        np.savez(path, t=times, **{layout: values})
    code, out, err = run(["track", "--robot", "ur5", "--trajectory", str(path), "--json"], capsys)
    assert code == 0, err
    summary = json.loads(out)
    assert summary["task"] == layout and summary["trajectory"] == "path"
    assert summary["steps"] == 501
    assert max(summary["max"].values()) < 1e-3


def test_a_pose_file_feeds_a_position_task_and_a_bad_quaternion_is_refused(tmp_path, capsys) -> None:
    robot = fik.load_robot("ur5")
    times, poses = waypoint_rows(robot)
    path = tmp_path / "poses.npz"
    np.savez(path, t=times, pose=np.array([pin.SE3ToXYZQUAT(pose) for pose in poses]))
    code, out, _ = run(["track", "--robot", "ur5", "--trajectory", str(path), "--task", "position", "--json"], capsys)
    assert code == 0 and json.loads(out)["task"] == "position"
    table = np.array([pin.SE3ToXYZQUAT(pose) for pose in poses])
    table[2, 3:] *= 2.0
    np.savez(path, t=times, pose=table)
    code, _, err = run(["track", "--robot", "ur5", "--trajectory", str(path)], capsys)
    assert code == 2
    assert re.search(r"waypoint 2: the quaternion \(qx, qy, qz, qw\) \[.*\] has norm 2; expected a unit", err)


def test_solve_from_the_command_line(tmp_path, capsys) -> None:
    robot = fik.load_robot("ur5")
    rng = np.random.default_rng(4)
    targets = [pin.SE3ToXYZQUAT(robot.transform_frame_to_world(robot.random_configuration(rng))) for _ in range(3)]
    code, out, err = run(
        ["solve", "--robot", UR5_URDF, "--frame", "tool0", "--target", *map(str, targets[0]), "--json"], capsys
    )
    assert code == 0, err
    solution = json.loads(out)["solutions"][0]
    reached = robot.transform_frame_to_world(np.array(solution["q"]))
    assert solution["success"] and np.linalg.norm(pin.log6(reached.actInv(pin.XYZQUATToSE3(targets[0]))).vector) < 1e-5
    path = tmp_path / "targets.csv"
    path.write_text("x,y,z,qx,qy,qz,qw\n" + "\n".join(",".join(map(str, row)) for row in targets), encoding="utf-8")
    code, out, _ = run(["solve", "--robot", "ur5", "--target-file", str(path)], capsys)
    assert code == 0 and out.count("solved:") == 3
    far = [5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    code, out, _ = run(["solve", "--robot", "ur5", "--target", *map(str, far)], capsys)
    assert code == 1 and "NOT solved" in out
    code, _, err = run(["solve", "--robot", "ur5", "--target", "0", "0", "0", "0", "0", "0", "2"], capsys)
    assert code == 2 and "norm 2" in err


def test_a_5_dof_arm_by_path_runs_a_task_of_its_rank_without_a_warning(capsys) -> None:
    """The SO-101's URDF by path got a 6-D pose task, which its 5 joints cannot track, and
    every run warned of a singular start with advice that did not apply. Its default task now
    follows the frame's rank, and it tracks to IAE <= 1e-4 with no warning."""
    path = str(robot_descriptor("so101").urdf_path)
    assert fik.load_urdf(path).default_task == "position"
    assert fik.load_urdf(robot_descriptor("scara").urdf_path).default_task == "position_yaw"
    assert fik.load_urdf(UR5_URDF).default_task == "pose"
    with warnings.catch_warnings():
        warnings.simplefilter("error", fik.FeedbackIKWarning)
        code, out, err = run(["track", "--robot", path, "--json"], capsys)
    summary = json.loads(out)
    assert code == 0 and summary["task"] == "position", err
    assert max(summary["iae"].values()) <= 1e-4


TALOS_STACK = """
[[stack]]
kind = "pose"
frame = "left_sole_link"
priority = 0

[[stack]]
kind = "pose"
frame = "right_sole_link"
priority = 0

[[stack]]
kind = "center_of_mass"
priority = 0

[[stack]]
kind = "pose"
frame = "gripper_left_base_link"
priority = 1
path = "circle"
radius = 0.05

[[stack]]
kind = "joint"
priority = 2
"""


def test_a_stack_file_on_a_humanoid_by_path_gives_the_python_stacks_numbers(tmp_path, capsys) -> None:
    """There was no --floating-base and no way to run a stack of one's own: a humanoid URDF by
    path ran fixed at its pelvis with one task. --stack FILE (the descriptors' [[stack]] format)
    with --floating-base runs the same numbers as the same stack through the API."""
    from feedback_ik.standard_paths import read_stack_file, stack_from_entries

    talos = str(robot_descriptor("talos").urdf_path)
    file = tmp_path / "stack.toml"
    file.write_text(TALOS_STACK)
    code, out, err = run(
        ["track", "--robot", talos, "--floating-base", "--stack", str(file), "--duration", "1", "--json"], capsys
    )
    assert code == 0, err
    summary = json.loads(out)
    robot = fik.load_urdf(talos, floating_base=True)
    assert robot.floating_base == "free-flyer"
    tasks, paths = stack_from_entries(robot, read_stack_file(file), str(file), 1.0)
    report = json.loads(json.dumps(fik.FeedbackIK(robot, tasks).track(paths, progress=False).task_report()))
    assert summary["tasks"].keys() == report.keys() and len(report) == 5
    for name, figures in report.items():
        for key, value in figures.items():
            np.testing.assert_allclose(summary["tasks"][name][key], value, rtol=1e-9, atol=1e-15, err_msg=name)
    assert np.max(report["pose:left_sole_link"]["max"]) < 1e-6  # the feet stay planted


@pytest.mark.parametrize(
    ("text", "flags", "message"),
    [
        ("", [], r"holds no \[\[stack\]\] table"),
        ("[[stack]]\nkind = 'pose'\n", [], r"stack entry 0 \(pose\): priority is None"),
        ("[[stack\n", [], r"cannot read stack file"),
        (TALOS_STACK, ["--task", "pose"], r"--stack sets the tasks and their paths; drop --task"),
        ("[[stack]]\nkind = 'center_of_mass'\npriority = 0\n", [], r"no task with a path"),
    ],
)
def test_a_bad_stack_file_is_refused_in_one_line(text: str, flags: list[str], message: str, tmp_path, capsys) -> None:
    file = tmp_path / "stack.toml"
    file.write_text(text)
    code, _, err = run(["track", "--robot", UR5_URDF, "--stack", str(file), *flags], capsys)
    assert code == 2 and re.search(message, err) and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("argv", [["track", "--robot", "talos"], ["live", "--robot", "talos"], ["inspect", "talos"]])
def test_floating_base_is_for_a_urdf_path(argv: list[str], capsys) -> None:
    """Every command that loads a robot refuses it for a stock one (inspect ignored it)."""
    code, _, err = run([*argv, "--floating-base"], capsys)
    assert code == 2 and "--floating-base applies to a URDF path" in err


def test_inspect_suggests_a_starter_stack_that_track_runs(capsys, tmp_path) -> None:
    """A humanoid by path with --floating-base: inspect names its feet and prints a starter
    stack (feet and centre of mass held, both hands on circles, the posture), which track runs."""
    talos = str(robot_descriptor("talos").urdf_path)
    code, out, err = run(["inspect", talos], capsys)
    assert code == 0 and "feet: left_sole_link, right_sole_link; with --floating-base" in out, err
    code, out, err = run(["inspect", talos, "--floating-base", "--json"], capsys)
    listing = json.loads(out)
    assert code == 0, err
    stack = listing["starter_stack"]
    assert [(entry["kind"], entry.get("frame"), entry["priority"]) for entry in stack] == [
        ("pose", "left_sole_link", 0),
        ("pose", "right_sole_link", 0),
        ("center_of_mass", None, 0),
        ("pose", "gripper_left_base_link", 1),
        ("pose", "gripper_right_base_link", 1),
        ("joint", None, 2),
    ]
    code, text, _ = run(["inspect", talos, "--floating-base"], capsys)
    stack_file = tmp_path / "stack.toml"
    stack_file.write_text(text.split("--stack stack.toml):\n", 1)[1], encoding="utf-8")
    code, out, err = run(
        ["track", "--robot", talos, "--floating-base", "--stack", str(stack_file), "--duration", "0.5", "--json"],
        capsys,
    )
    summary = json.loads(out)
    assert code == 0, err
    assert summary["tasks"]["pose:left_sole_link"]["max"] <= 1e-6
    assert summary["tasks"]["pose:gripper_left_base_link"]["max"] <= 1e-4
