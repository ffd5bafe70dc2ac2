"""The URDF and its checks: Tab. 1 round trip, out-of-plane inertias, broken descriptions."""

from __future__ import annotations

import dataclasses
import re
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

import jumpbot_pin
from jumpbot_pin import DEFAULT_URDF, DescriptionError, load_description
from jumpbot_pin.description import build_model, check_built_model

# Tab. 1 of the paper, typed in from the paper: mass / kg, length / mm, COG (x, z) / mm, inertia / kg mm^2.
TAB1 = {
    "foot": (0.399, 93.5, (70.7, -3.4), 1057.0),
    "shank": (0.963, 255.0, (127.8, 10.5), 7487.0),
    "thigh": (1.033, 254.0, (119.2, -12.0), 7440.0),
    "trunk": (2.031, 370.0, (186.4, -12.0), 20366.0),
}
#: The joint at the far end of each link (the trunk ends in its top frame).
DISTAL = {"foot": "ankle", "shank": "knee", "thigh": "hip", "trunk": "trunk_top"}

URDF_TEXT = DEFAULT_URDF.read_text(encoding="utf-8")


# -- Tab. 1 round trip ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("link", list(TAB1))
def test_tab1_read_back_from_pinocchio(robot, link):
    mass, length_mm, (cog_x_mm, cog_z_mm), inertia_kgmm2 = TAB1[link]
    for m in (robot.air, robot.ground):
        model = m.model
        fid = model.getFrameId(link)
        frame = model.frames[fid]
        jid = frame.parentJoint
        # The link frame is its joint frame (URDF): the body inertia is expressed there.
        assert np.allclose(frame.placement.homogeneous, np.eye(4), atol=1e-15)
        inertia = model.inertias[jid]
        assert inertia.mass == pytest.approx(mass, rel=1e-12)
        lever = np.asarray(inertia.lever)
        # Along the link (x) and perpendicular to it in the plane (z); nothing out of the plane.
        assert lever[0] == pytest.approx(cog_x_mm * 1e-3, abs=1e-12)
        assert lever[2] == pytest.approx(cog_z_mm * 1e-3, abs=1e-12)
        assert lever[1] == pytest.approx(0.0, abs=1e-15)
        # Pinocchio's Inertia.inertia is about the COG; the plane normal is y.
        assert inertia.inertia[1, 1] == pytest.approx(inertia_kgmm2 * 1e-6, rel=1e-12)
        assert inertia.inertia[0, 1] == 0.0 and inertia.inertia[1, 2] == 0.0
        # Length: proximal joint to distal joint (foot: tip to ankle), along the link's x axis.
        distal = DISTAL[link]
        if model.existJointName(distal):
            offset = np.asarray(model.jointPlacements[model.getJointId(distal)].translation)
        else:
            offset = np.asarray(model.frames[model.getFrameId(distal)].placement.translation)
        assert offset == pytest.approx([length_mm * 1e-3, 0.0, 0.0], abs=1e-12)


@pytest.mark.parametrize("link", list(TAB1))
def test_tab1_read_back_from_description(robot, link):
    mass, length_mm, (cog_x_mm, cog_z_mm), inertia_kgmm2 = TAB1[link]
    desc = robot.description
    inertial = desc.inertials[link]
    assert inertial.mass == pytest.approx(mass, rel=1e-12)
    assert inertial.com == pytest.approx([cog_x_mm * 1e-3, 0.0, cog_z_mm * 1e-3], abs=1e-12)
    assert inertial.inertia[1, 1] == pytest.approx(inertia_kgmm2 * 1e-6, rel=1e-12)
    distal = DISTAL[link] if link != "trunk" else "trunk_top_fixed"
    assert np.linalg.norm(desc.joints[distal].origin[:3, 3]) == pytest.approx(length_mm * 1e-3, abs=1e-12)
    assert robot.link_lengths[link] == pytest.approx(length_mm * 1e-3, abs=1e-12)


def test_total_mass_is_tab1_sum(robot):
    expected = sum(row[0] for row in TAB1.values())
    assert robot.mass == pytest.approx(expected, rel=1e-12)
    assert robot.air.total_mass == pytest.approx(expected, rel=1e-12)
    assert robot.ground.total_mass == pytest.approx(expected, rel=1e-12)
    assert robot.description.total_mass == pytest.approx(expected, rel=1e-12)


def test_motor_limits_and_passive_joints(robot):
    assert robot.torque_limit == pytest.approx([20.0, 20.0, 20.0])
    effort = robot.air.limits.effort
    assert effort[:3] == pytest.approx([0.0, 0.0, 0.0])
    assert robot.air.joint_names == ("tip_x", "tip_z", "toe", "ankle", "knee", "hip")
    assert robot.ground.joint_names == ("toe", "ankle", "knee", "hip")
    assert robot.air.nq == 6 and robot.ground.nq == 4


def test_zero_pose_points_straight_up(robot):
    poses = robot.air.link_poses(np.zeros(6))
    height = 0.0
    for link in ("foot", "shank", "thigh", "trunk"):
        pose = poses[link]
        assert pose.joint == pytest.approx([0.0, height], abs=1e-12)
        assert pose.angle == pytest.approx(0.0, abs=1e-12)
        # Link z = x turned 90 deg CCW in the side view: up -> -x; COG (x_l, z_l) -> world (-z_l, up + x_l).
        cog_x, cog_z = (c * 1e-3 for c in TAB1[link][2])
        assert pose.cog == pytest.approx([-cog_z, height + cog_x], abs=1e-12)
        height += TAB1[link][1] * 1e-3
    assert poses["trunk"].distal == pytest.approx([0.0, height], abs=1e-12)


def test_positive_angle_turns_counter_clockwise(robot):
    # A small positive foot angle tilts the robot towards -x (CCW seen with x right, z up).
    poses = robot.air.link_poses([0.0, 0.0, 0.1, 0.0, 0.0, 0.0])
    assert poses["trunk"].distal[0] < 0.0
    assert poses["foot"].angle == pytest.approx(0.1, abs=1e-12)
    # Every rotational joint turns about -y in the world: its column of the spatial Jacobian has
    # angular part (0, -1, 0) at any pose (the plane normal is y).
    model, data = robot.air.model, robot.air.data
    q = np.array([0.2, -0.1, 0.4, -0.3, 0.5, -0.6])
    jac = pin.computeJointJacobians(model, data, q)
    for name in ("toe", "ankle", "knee", "hip"):
        column = model.joints[model.getJointId(name)].idx_v
        assert jac[3:, column] == pytest.approx([0.0, -1.0, 0.0], abs=1e-14)
        assert jac[1, column] == pytest.approx(0.0, abs=1e-14)


# -- out-of-plane inertias -----------------------------------------------------------------------------------
def _inertia_elements(xml: str):
    root = ET.fromstring(xml)
    for link in root.iter("link"):
        inertia = link.find("inertial/inertia")
        if inertia is None:
            continue
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        values = {k: float(inertia.get(k)) for k in keys}
        yield link.get("name"), values


def test_urdf_inertias_positive_definite_and_triangle():
    seen = set()
    for name, v in _inertia_elements(URDF_TEXT):
        tensor = np.array(
            [[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]], [v["ixz"], v["iyz"], v["izz"]]]
        )
        principal = np.linalg.eigvalsh(tensor)
        assert principal[0] > 0.0, name
        a, b, c = principal
        assert c <= a + b, name
        seen.add(name)
    assert seen == set(TAB1)


def _with_out_of_plane(xml: str, ixx_factor: float, izz_factor: float) -> str:
    def repl(match):
        ixx, iyy, izz = (float(match.group(k)) for k in ("ixx", "iyy", "izz"))
        return f'ixx="{ixx * ixx_factor!r}" ixy="0" ixz="0" iyy="{iyy!r}" iyz="0" izz="{izz * izz_factor!r}"'

    pattern = r'ixx="(?P<ixx>[^"]+)" ixy="0" ixz="0" iyy="(?P<iyy>[^"]+)" iyz="0" izz="(?P<izz>[^"]+)"'
    out, count = re.subn(pattern, repl, xml)
    assert count == 4
    return out


def test_out_of_plane_inertia_does_not_change_planar_dynamics(robot, tmp_path, rng):
    # ixx and izz scaled differently (keeping the triangle inequality): a different body, same plane motion.
    path = tmp_path / "other.urdf"
    path.write_text(_with_out_of_plane(URDF_TEXT, 1.7, 0.8), encoding="utf-8")
    other = jumpbot_pin.load(path, actuators="ideal")
    assert other.air.model.inertias[3].inertia[0, 0] != pytest.approx(
        robot.air.model.inertias[3].inertia[0, 0]
    )
    for _ in range(5):
        q = rng.uniform(-1.5, 1.5, 6)
        v = rng.normal(size=6)
        for a, b in ((robot.air, other.air), (robot.ground, other.ground)):
            qq, vv = q[6 - a.nq :], v[6 - a.nv :]
            np.testing.assert_allclose(a.mass_matrix(qq), b.mass_matrix(qq), rtol=1e-13, atol=1e-16)
            np.testing.assert_allclose(a.coriolis(qq, vv), b.coriolis(qq, vv), rtol=1e-12, atol=1e-14)
            np.testing.assert_allclose(a.gravity(qq), b.gravity(qq), rtol=1e-13, atol=1e-14)


def test_changing_in_plane_inertia_does_change_h(robot, tmp_path):
    # Control for the test above: the comparison can fail.
    xml = URDF_TEXT.replace('iyy="0.007487"', 'iyy="0.008"')
    path = tmp_path / "other.urdf"
    path.write_text(xml, encoding="utf-8")
    other = jumpbot_pin.load(path, actuators="ideal")
    q = np.full(6, 0.3)
    assert not np.allclose(robot.air.mass_matrix(q), other.air.mass_matrix(q), rtol=1e-9)


# -- broken descriptions -------------------------------------------------------------------------------------
def _remove_link(xml: str, name: str) -> str:
    out, count = re.subn(rf'<link name="{name}">.*?</link>', "", xml, flags=re.S)
    assert count == 1
    return out


def _edit_joint(xml: str, name: str, old: str, new: str) -> str:
    start = xml.index(f'<joint name="{name}"')
    end = xml.index("</joint>", start)
    block = xml[start:end]
    assert old in block, (name, old)
    return xml[:start] + block.replace(old, new, 1) + xml[end:]


def _edit_link(xml: str, name: str, old: str, new: str) -> str:
    start = xml.index(f'<link name="{name}">')
    end = xml.index("</link>", start)
    block = xml[start:end]
    assert old in block, (name, old)
    return xml[:start] + block.replace(old, new, 1) + xml[end:]


XML_DECLARATION = '<?xml version="1.0"?>'
BROKEN = {
    "unparseable": (lambda x: x[: len(x) // 2], None),
    "not_a_robot": (lambda x: "<?xml version='1.0'?><model name='x'/>", None),
    "missing_link": (lambda x: _remove_link(x, "trunk"), "trunk"),
    "missing_parent_link": (
        lambda x: _edit_joint(x, "knee", '<parent link="shank"/>', '<parent link="shin"/>'),
        "knee",
    ),
    "zero_mass": (lambda x: _edit_link(x, "shank", 'mass value="0.963"', 'mass value="0"'), "shank"),
    "negative_mass": (lambda x: _edit_link(x, "thigh", 'mass value="1.033"', 'mass value="-1.033"'), "thigh"),
    "non_pd_inertia": (lambda x: _edit_link(x, "trunk", 'iyy="0.020366"', 'iyy="-0.020366"'), "trunk"),
    "zero_inertia": (
        lambda x: _edit_link(x, "foot", 'ixx="0.0002114"', 'ixx="0"'),
        "foot",
    ),
    "triangle_inequality": (lambda x: _edit_link(x, "foot", 'ixx="0.0002114"', 'ixx="0.003"'), "foot"),
    "revolute_axis_in_plane": (
        lambda x: _edit_joint(x, "knee", 'axis xyz="0 -1 0"', 'axis xyz="1 0 0"'),
        "knee",
    ),
    "revolute_axis_tilted": (
        lambda x: _edit_joint(x, "hip", 'axis xyz="0 -1 0"', 'axis xyz="0 -1 0.1"'),
        "hip",
    ),
    "revolute_origin_tilts_axis": (
        lambda x: _edit_joint(x, "ankle", 'rpy="0 0 0"', 'rpy="0.2 0 0"'),
        "ankle",
    ),
    "prismatic_axis_out_of_plane": (
        lambda x: _edit_joint(x, "tip_x", 'axis xyz="1 0 0"', 'axis xyz="0 1 0"'),
        "tip_x",
    ),
    "continuous_joint": (lambda x: _edit_joint(x, "hip", 'type="revolute"', 'type="continuous"'), "hip"),
    "xml_entity": (
        lambda x: x.replace(
            '<?xml version="1.0"?>', '<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY m "2.031">]>'
        ).replace('mass value="2.031"', 'mass value="&m;"'),
        None,
    ),
    "doctype": (
        lambda x: x.replace('<?xml version="1.0"?>', '<?xml version="1.0"?>\n<!DOCTYPE robot>'),
        None,
    ),
    "missing_joint": (lambda x: re.sub(r'<joint name="knee".*?</joint>', "", x, flags=re.S), "thigh"),
    "duplicate_joint_name": (lambda x: _edit_joint(x, "hip", 'name="hip"', 'name="knee"'), "knee"),
    "nan_joint_origin": (lambda x: _edit_joint(x, "knee", 'xyz="0.255 0 0"', 'xyz="nan 0 0"'), "knee"),
    "limits_reversed": (
        lambda x: _edit_joint(x, "knee", 'lower="-0.1" upper="2.6"', 'lower="2.6" upper="-0.1"'),
        "knee",
    ),
}


@pytest.mark.parametrize("case", list(BROKEN))
def test_broken_description_raises_naming_the_element(tmp_path, case):
    edit, element = BROKEN[case]
    path = tmp_path / f"{case}.urdf"
    path.write_text(edit(URDF_TEXT), encoding="utf-8")
    with pytest.raises(DescriptionError) as info:
        jumpbot_pin.load(path)
    expected = str(path) if element is None else element
    assert info.value.element == expected
    assert expected in str(info.value)
    # The description layer alone raises the same.
    with pytest.raises(DescriptionError):
        load_description(path, required_links=jumpbot_pin.JUMPBOT_LINKS)


def test_missing_file_raises(tmp_path):
    path = tmp_path / "nope.urdf"
    with pytest.raises(DescriptionError) as info:
        jumpbot_pin.load(path)
    assert str(path) in str(info.value)


def test_unmodified_copy_loads(tmp_path, robot):
    # Control for the broken cases: the untouched text loads and gives the same model.
    path = tmp_path / "copy.urdf"
    path.write_text(URDF_TEXT, encoding="utf-8")
    copy = jumpbot_pin.load(path, actuators="ideal")
    q = np.linspace(-0.5, 0.5, 6)
    np.testing.assert_array_equal(copy.air.mass_matrix(q), robot.air.mass_matrix(q))


def test_description_from_string():
    desc = load_description(URDF_TEXT)
    assert desc.source == "<string>"
    assert set(jumpbot_pin.JUMPBOT_LINKS) <= set(desc.links)


# -- what is checked is what Pinocchio builds ----------------------------------------------------------------
def test_a_moving_body_without_inertia_is_refused_naming_its_joint(tmp_path):
    path = tmp_path / "massless.urdf"
    path.write_text(re.sub(r'(<link name="trunk">)\s*<inertial>.*?</inertial>', r"\1", URDF_TEXT, flags=re.S))
    description = load_description(path)  # a link without <inertial> is a massless frame, as URDF allows ...
    with pytest.raises(DescriptionError) as info:
        build_model(description)  # ... but the hip then moves nothing: H is singular
    assert info.value.element == "hip" and "singular" in str(info.value)
    with pytest.raises(DescriptionError) as info:
        jumpbot_pin.load(path)  # the jumping robot's four bodies must have mass: named before
    assert info.value.element == "trunk" and "<inertial>" in str(info.value)


def test_inertial_without_origin_puts_the_cog_at_the_link_origin(tmp_path, robot):
    text = _edit_link(URDF_TEXT, "trunk", '<origin xyz="0.1864 0 -0.012" rpy="0 0 0"/>', "")
    other = jumpbot_pin.load(text)
    jid = other.air.model.getJointId("hip")
    np.testing.assert_array_equal(other.air.model.inertias[jid].lever, 0.0)
    assert other.mass == pytest.approx(robot.mass, rel=1e-15)
    assert np.linalg.norm(robot.air.model.inertias[jid].lever) > 0.1


@pytest.mark.parametrize(
    "edit",
    [
        lambda inertial: dataclasses.replace(inertial, mass=inertial.mass * 1.001),
        lambda inertial: dataclasses.replace(inertial, com=inertial.com + [0.0, 0.0, 1e-3]),
        lambda inertial: dataclasses.replace(inertial, inertia=inertial.inertia * 1.01),
    ],
)
def test_the_built_model_is_held_against_the_checked_description(edit):
    description = load_description()
    model = build_model(description)  # the shipped description passes its own cross-check
    check_built_model(description, model)
    inertials = dict(description.inertials, thigh=edit(description.inertials["thigh"]))
    with pytest.raises(DescriptionError) as info:
        check_built_model(dataclasses.replace(description, inertials=inertials), model)
    assert info.value.element == "thigh"


def test_a_moved_joint_is_caught_by_the_cross_check():
    description = load_description()
    model = build_model(description)
    knee = description.joints["knee"]
    origin = knee.origin.copy()
    origin[0, 3] += 1e-4
    joints = dict(description.joints, knee=dataclasses.replace(knee, origin=origin))
    with pytest.raises(DescriptionError) as info:
        check_built_model(dataclasses.replace(description, joints=joints), model)
    assert info.value.element == "knee"


def test_pinocchio_parser_noise_stays_off_the_terminal(capfd):
    description = load_description()
    unreadable = URDF_TEXT.replace('mass value="2.031"', 'mass value="heavy"')
    with pytest.raises(
        DescriptionError
    ) as info:  # Pinocchio builds a massless trunk: the cross-check sees it
        build_model(dataclasses.replace(description, xml=unreadable))
    assert info.value.element == "trunk"
    twice = _edit_joint(URDF_TEXT, "hip", 'name="hip"', 'name="knee"')
    with pytest.raises(DescriptionError) as info:  # Pinocchio refuses: its first error line, on one line
        build_model(dataclasses.replace(description, xml=twice))
    assert "not unique" in str(info.value) and "\n" not in str(info.value)
    captured = capfd.readouterr()
    assert "Error" not in captured.err and "link.cpp" not in captured.err
