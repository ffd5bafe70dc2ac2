"""Hostile input to the robot description and the model functions (issue 30, items 7-26; issue 23).

Each case is one a hostile-input campaign found ending in a hang, a raw traceback, NaN, a wrong number or
a silently different robot; each must now be a DescriptionError naming the link or joint, or an
InvalidArgumentError naming the argument. Destructive files (a FIFO, a sparse file) live in tmp_path; a
case that could hang or eat memory on a regression runs in a subprocess with a timeout and a memory cap.
"""

from __future__ import annotations

import os
import re
import resource
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import jumpbot_pin
from jumpbot_pin import DEFAULT_URDF, DescriptionError, InvalidArgumentError, load_description
from jumpbot_pin.checks import MAX_COORDINATE
from jumpbot_pin.description.urdf import MAX_URDF_BYTES
from jumpbot_pin.dynamics.partition import partition

URDF_TEXT = DEFAULT_URDF.read_text(encoding="utf-8")
#: (q3, q4, q5, q6) of a crouch; air q = (q1, q2, *Q_GROUND).
Q_GROUND = [0.45, -1.2, 2.3, -1.9]


def _edit(xml: str, start: str, old: str, new: str) -> str:
    """Replace ``old`` by ``new`` once in the element that begins with ``start`` (up to its closing tag)."""
    begin = xml.index(start)
    end = xml.index("</", begin)
    block = xml[begin:end]
    assert old in block, (start, old)
    return xml[:begin] + block.replace(old, new, 1) + xml[end:]


def _joint(name: str, old: str, new: str) -> str:
    return _edit(URDF_TEXT, f'<joint name="{name}"', old, new)


def _link(name: str, old: str, new: str) -> str:
    return _edit(URDF_TEXT, f'<link name="{name}">', old, new)


def _refused(text_or_path, element: str, *words: str) -> DescriptionError:
    with pytest.raises(DescriptionError) as info:
        jumpbot_pin.load(text_or_path)
    assert info.value.element == element, str(info.value)
    for word in words:
        assert word in str(info.value)
    return info.value


def _run_isolated(code: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter with 2 GiB of address space and a wall-clock timeout."""

    def cap_memory():
        resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30))

    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=cap_memory,
    )


_LOAD_AND_PRINT = """
    import sys
    from jumpbot_pin import DescriptionError, load_description
    try:
        load_description(sys.argv[1] if len(sys.argv) > 1 else {path!r})
    except DescriptionError as exc:
        print(type(exc).__name__, exc.element, exc.problem)
"""


# -- item 7: what is read is a bounded regular file ------------------------------------------------------
def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "robot.urdf"
    os.mkfifo(fifo)  # nobody writes to it: reading it would block for ever
    result = _run_isolated(_LOAD_AND_PRINT.format(path=str(fifo)))
    assert result.returncode == 0, result.stderr
    assert (
        result.stdout.strip()
        == f"DescriptionError {fifo} not a regular file (a FIFO, a device or a folder is not read)"
    )


def test_a_device_is_refused_before_it_is_read():
    # /dev/zero, read-only: reading it whole ran out of memory (MemoryError)
    result = _run_isolated(_LOAD_AND_PRINT.format(path="/dev/zero"))
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("DescriptionError /dev/zero not a regular file")


def test_a_file_over_the_size_cap_is_refused_from_its_size(tmp_path):
    path = tmp_path / "large.urdf"
    with open(path, "wb") as file:  # sparse: no disk used
        file.truncate(MAX_URDF_BYTES + 1)
    error = _refused(path, str(path), f"{MAX_URDF_BYTES + 1} bytes", "MAX_URDF_BYTES = 4194304")
    assert "4 MiB" in str(error)


def test_urdf_text_over_the_size_cap_is_refused():
    text = URDF_TEXT.replace("</robot>", "<!--" + "x" * MAX_URDF_BYTES + "--></robot>")
    _refused(text, "<string>", "MAX_URDF_BYTES")


def test_a_file_just_under_the_cap_loads_quietly(capfd):
    pad = MAX_URDF_BYTES - len(URDF_TEXT.encode()) - 16
    robot = jumpbot_pin.load(URDF_TEXT.replace("</robot>", "<!--" + "x" * pad + "--></robot>"))
    assert robot.mass == pytest.approx(4.426, rel=1e-12)
    captured = capfd.readouterr()
    assert captured.out == "" and captured.err == ""


# -- item 12: raw tracebacks become named errors ---------------------------------------------------------
@pytest.mark.parametrize("encoding", ["utf-16", "latin-1"])
def test_a_file_that_is_not_utf8_is_refused(tmp_path, encoding):
    path = tmp_path / "robot.urdf"
    path.write_bytes(
        URDF_TEXT.replace("jumpbot:", "jumpbot\u00e9:").encode(encoding)
    )  # was UnicodeDecodeError
    _refused(path, str(path), "not UTF-8 text")


def test_urdf_text_with_a_byte_order_mark_is_text_not_a_path():
    assert jumpbot_pin.load("\ufeff" + URDF_TEXT).description.source == "<string>"  # was read as a file name


def test_a_boolean_is_not_a_positive_number():
    from jumpbot_pin.checks import as_positive

    with pytest.raises(InvalidArgumentError) as info:  # was 1.0
        as_positive(True, "timeout")
    assert info.value.argument == "timeout" and "boolean" in str(info.value)


@pytest.mark.parametrize("axis", ["0 -1", "0 -1 0 0"])
def test_an_axis_of_two_or_four_numbers_is_refused_naming_the_joint(axis):
    _refused(_joint("knee", 'axis xyz="0 -1 0"', f'axis xyz="{axis}"'), "knee", "3 numbers")  # was ValueError


BIG_NUMBERS = {
    "link_mass": (lambda: _link("foot", 'mass value="0.399"', 'mass value="1e300"'), "foot", "MAX_LINK_MASS"),
    "link_inertia": (lambda: _link("foot", 'iyy="0.001057"', 'iyy="1e300"'), "foot", "MAX_LINK_INERTIA"),
    "inertial_origin": (
        lambda: _link("foot", 'xyz="0.0707 0 -0.0034"', 'xyz="1e300 0 -0.0034"'),
        "foot",
        "MAX_LENGTH",
    ),
    "joint_origin": (lambda: _joint("knee", 'xyz="0.255 0 0"', 'xyz="1e300 0 0"'), "knee", "MAX_LENGTH"),
    "reduction": (
        lambda: URDF_TEXT.replace(
            '"knee_motor"><mechanicalReduction>8<', '"knee_motor"><mechanicalReduction>1e300<'
        ),
        "knee_transmission",
        "MAX_GEAR_RATIO",
    ),
}


@pytest.mark.parametrize("case", list(BIG_NUMBERS))
def test_a_number_of_1e300_in_the_urdf_is_refused_naming_the_element(case):
    # were LinAlgError (joint origin), OverflowError (reduction), "toe" for the foot's mass (item 23)
    edit, element, bound = BIG_NUMBERS[case]
    _refused(edit(), element, bound)


@pytest.mark.parametrize("path", [5, b"/tmp/robot.urdf", 1.5])
def test_a_path_that_is_not_a_string_is_refused_naming_the_argument(path):
    with pytest.raises(InvalidArgumentError) as info:  # was TypeError
        jumpbot_pin.load(path)
    assert info.value.argument == "path"
    with pytest.raises(InvalidArgumentError) as info:
        load_description(path)
    assert info.value.argument == "source"
    with pytest.raises(InvalidArgumentError) as info:
        jumpbot_pin.load_planar(path)
    assert info.value.argument == "path"


# -- item 13: load's motor figures -------------------------------------------------------------------------
@pytest.mark.parametrize(
    "argument, value",
    [
        ("supply_voltage", 10**400),  # was OverflowError
        ("gear_efficiency", "0.8"),  # was TypeError
        ("current_limit", True),
        ("supply_voltage", 1e300),
    ],
)
def test_a_motor_figure_of_the_wrong_type_or_size_is_refused_naming_it(argument, value):
    with pytest.raises(InvalidArgumentError) as info:
        jumpbot_pin.load(**{argument: value})
    assert info.value.argument == argument
    assert len(str(info.value)) < 200  # a 401-digit integer is not printed whole


def test_motor_figures_in_range_are_kept_as_floats():
    robot = jumpbot_pin.load(supply_voltage=24, gear_efficiency=np.float32(0.5))
    parameters = robot.actuators.parameters[0]
    assert type(parameters.supply_voltage) is float and parameters.supply_voltage == 24.0
    assert type(parameters.gear_efficiency) is float and parameters.gear_efficiency == 0.5


# -- item 17: coordinates within the bound where the answers are accurate --------------------------------
@pytest.fixture(scope="module")
def robot():
    return jumpbot_pin.load()


@pytest.mark.parametrize(
    "call, q1",
    [
        (lambda m, q: m.com_jacobian(q), 1.7e308),  # had a NaN row
        (lambda m, q: m.centroidal_map(q), 1e300),  # NaN
        (lambda m, q: m.centroidal_map(q), 1e17),  # off by 1 024
        (lambda m, q: m.frame_jacobian("trunk_top", q), 1e15),  # wrong
        (lambda m, q: m.forward_dynamics(q, np.zeros(6), np.zeros(3)), 1e15),  # the fast path too
        (lambda m, q: m.mass_matrix(q), -2 * MAX_COORDINATE),
    ],
)
def test_a_coordinate_beyond_the_bound_is_refused_with_the_bound(robot, call, q1):
    q = np.array([q1, 0.0, *Q_GROUND])
    with pytest.raises(InvalidArgumentError) as info:
        call(robot.air, q)
    assert info.value.argument == "q"
    assert f"|q[0]| = {abs(q1):.6g} is above 10000 (m or rad)" in str(info.value)


def test_at_the_bound_the_answers_keep_their_digits(robot):
    # The bound's promise: at |q1| = |q2| = MAX_COORDINATE the tip-position-free quantities equal those at
    # the origin to 2e-11 relative (measured ≤ 4e-12); at 1e15 they were wrong in the 1st digit.
    m = robot.air
    q0 = np.array([0.0, 0.0, *Q_GROUND])
    far = np.array([MAX_COORDINATE, -MAX_COORDINATE, *Q_GROUND])
    v = np.array([0.3, -0.2, 1.0, 2.0, -1.0, 0.5])
    for call in (
        lambda q: m.com_jacobian(q),
        lambda q: m.frame_jacobian("trunk_top", q),
        lambda q: m.centroidal_map(q),
        lambda q: np.array([m.centroidal_angular_momentum(q, v)]),
        lambda q: m.com(q) - q[:2],
        lambda q: m.mass_matrix(q),
    ):
        reference = call(q0)
        assert np.max(np.abs(call(far) - reference)) <= 2e-11 * max(1.0, np.max(np.abs(reference)))


def test_a_pivot_beyond_the_bound_is_blamed_not_q(robot):
    # item 23: was "argument 'q': too large"
    with pytest.raises(InvalidArgumentError) as info:
        robot.ground_reaction(Q_GROUND, np.zeros(4), np.zeros(3), pivot=(1e300, 0.0))
    assert info.value.argument == "pivot" and "10000" in str(info.value)
    with pytest.raises(InvalidArgumentError) as info:
        robot.ground_at((0.0, -1e5))
    assert info.value.argument == "pivot"
    reaction = robot.ground_reaction(Q_GROUND, np.zeros(4), np.zeros(3), pivot=(MAX_COORDINATE, 0.0))
    np.testing.assert_allclose(
        reaction, robot.ground_reaction(Q_GROUND, np.zeros(4), np.zeros(3)), rtol=1e-10
    )


# -- item 18, 19: mass where there is none; inertia checks that overflowed ---------------------------------
def test_an_inertial_on_the_world_link_is_refused():
    inertial = (
        '<link name="world"><inertial><mass value="5"/>'
        '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
    )
    _refused(
        URDF_TEXT.replace('<link name="world"/>', inertial), "world", "the root link", "no mass"
    )  # 9.426 kg


def test_an_inertial_on_a_link_fixed_to_the_world_is_refused():
    fixed = (
        '<link name="stand"><inertial><mass value="5"/>'
        '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
        '<joint name="stand_fixed" type="fixed"><parent link="world"/><child link="stand"/></joint>'
    )
    _refused(URDF_TEXT.replace("</robot>", fixed + "</robot>"), "stand", "fixed to the root link 'world'")


@pytest.mark.parametrize("edit", [('ixx="0.0002114"', 'ixx="1e308"'), ('ixy="0"', 'ixy="1e308"')])
def test_an_inertia_entry_of_1e308_is_refused(edit):
    _refused(_link("foot", *edit), "foot", "MAX_LINK_INERTIA")  # was accepted: the check overflowed


def test_a_large_inertia_that_is_not_positive_definite_is_refused():
    # within the bound: the check on the scaled tensor sees it
    _refused(_link("foot", 'ixy="0"', 'ixy="9e5"'), "foot", "not positive definite")


# -- item 22: booleans, masked arrays, a non-symmetric H ---------------------------------------------------
BOOLEAN_CALLS = {
    "mass_matrix": (lambda m, q, v: m.mass_matrix(q), "q"),
    "com": (lambda m, q, v: m.com(q), "q"),
    "com_jacobian": (lambda m, q, v: m.com_jacobian(q), "q"),
    "coriolis": (lambda m, q, v: m.coriolis(q, v), "qv"),
    "forward_dynamics": (lambda m, q, v: m.forward_dynamics(q, v, [0.0, 0.0, 0.0]), "qv"),
    "kinetic_energy": (lambda m, q, v: m.kinetic_energy(q, v), "qv"),
}
BOOLEAN_CASES = [(call, where) for call, (_, args) in BOOLEAN_CALLS.items() for where in args]


@pytest.mark.parametrize("call, where", BOOLEAN_CASES)
@pytest.mark.parametrize("true", [True, np.True_])
def test_a_boolean_inside_a_vector_is_refused(robot, call, where, true):
    q = [0.0, 0.0, *Q_GROUND]
    v = [0.0] * 6
    (q if where == "q" else v)[3] = true  # was taken as 1.0
    fun = BOOLEAN_CALLS[call][0]
    with pytest.raises(InvalidArgumentError) as info:
        fun(robot.air, q, v)
    assert info.value.argument == where and "boolean" in str(info.value)


def test_a_boolean_inside_a_torque_is_refused(robot):
    with pytest.raises(InvalidArgumentError) as info:
        robot.air.forward_dynamics(np.zeros(6), np.zeros(6), [0.0, True, 0.0])
    assert info.value.argument == "tau"


def test_a_masked_array_is_refused(robot):
    q = np.ma.array([0.0, 0.0, *Q_GROUND], mask=[1, 0, 0, 0, 0, 0])
    with pytest.raises(InvalidArgumentError) as info:  # its masked value was used
        robot.air.com(q)
    assert info.value.argument == "q" and "masked" in str(info.value)
    with pytest.raises(InvalidArgumentError) as info:
        partition(np.ma.array(np.eye(3), mask=np.eye(3) == 0), np.zeros(3), np.zeros(3), 1)
    assert info.value.argument == "H"


def test_partition_refuses_a_non_symmetric_h():
    H = np.array([[2.0, 1.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]])
    with pytest.raises(InvalidArgumentError) as info:
        partition(H, np.zeros(3), np.zeros(3), 1)
    assert info.value.argument == "H" and "H[0, 1] - H[1, 0] = 1" in str(info.value)


def test_partition_accepts_round_off_asymmetry(robot):
    H = robot.air.mass_matrix(np.array([0.0, 0.0, *Q_GROUND]))
    H = H.copy()
    H[2, 3] *= 1 + 1e-13
    assert partition(H, np.zeros(6), np.zeros(6), 3)[0].shape == (3, 3)


# -- item 25 and issue 23: the robot's structure, refused at load ------------------------------------------
def test_a_knee_turning_about_plus_y_is_refused_at_load():
    _refused(_joint("knee", 'axis xyz="0 -1 0"', 'axis xyz="0 1 0"'), "knee", "[0.0, -1.0, 0.0]")


def test_a_thigh_attached_to_the_foot_is_refused_at_load():
    _refused(_joint("knee", '<parent link="shank"/>', '<parent link="foot"/>'), "knee", "'shank'")


def test_a_thigh_without_inertial_is_refused_naming_it():
    text = re.sub(r'(<link name="thigh">)\s*<inertial>.*?</inertial>', r"\1", URDF_TEXT, flags=re.S)
    load_description(text)  # a massless link is valid URDF ...
    _refused(text, "thigh", "<inertial>")  # ... but the robot loaded as 3.393 kg, 1.033 kg short


# -- item 26: nothing printed ------------------------------------------------------------------------------
def test_a_deeply_nested_urdf_is_refused_and_prints_nothing(capfd):
    deep = "<extra>" * 300 + "</extra>" * 300  # lxml's limit is 256: yourdfpy fell back to recovery parsing
    error = _refused(URDF_TEXT.replace("</robot>", deep + "</robot>"), "<string>", "XML parser refused it")
    assert "depth" in str(error)
    captured = capfd.readouterr()
    assert captured.out == "" and captured.err == ""  # was "Using different parsing approach."


@pytest.mark.parametrize("effort", ["1e300", "nan", "-1"])
def test_an_effort_limit_out_of_range_is_refused_naming_the_joint(effort):
    text = _joint("knee", 'effort="20"', f'effort="{effort}"')
    assert text != URDF_TEXT
    _refused(text, "knee", "effort limit")  # 1e300 and nan were a torque limit of 1e300 N m / NaN


@pytest.mark.parametrize("value", ["1", b"1", "0.8"])
def test_a_text_is_not_a_positive_number(value):
    from jumpbot_pin.checks import as_positive

    with pytest.raises(InvalidArgumentError) as info:  # float("1") took it for 1.0
        as_positive(value, "friction_coefficient")
    assert info.value.argument == "friction_coefficient" and "not a" in info.value.problem
