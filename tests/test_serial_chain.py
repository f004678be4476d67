"""The serial-chain model against pinocchio, against the paper's planar2 model, and its inputs.

pinocchio (the ``pin`` extra, installed by ``make venv``) is the independent reference: its
rnea, crba, computeCoriolisMatrix, computeGeneralizedGravity and computeJointTorqueRegressor on
the same chain. The DH importer is checked against the product of DH matrices, the URDF importer
by the paper's arm written as a URDF reproducing ``planar2`` to 1e-12 (through the change from
relative to absolute angles).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tests.conftest import TABLE1, free_motion_energies

from robtrack.chain import (
    Payload,
    chain_from_dh,
    chain_from_urdf,
    load_chain,
    pinocchio_inertia,
    resolve_description,
    rot_x,
    rot_z,
    to_pinocchio,
)
from robtrack.compiled import chain_code, dynamics
from robtrack.errors import InputError
from robtrack.models import MODELS, parameter_table
from robtrack.models.serial_chain import PARAMETERS_PER_JOINT
from robtrack.scenario import scenario_from_dict

CHAIN_ID = MODELS["serial_chain"].model_id
FLANGE_LOAD = Payload(2.5, np.array([0.01, -0.02, 0.08]), {"xx": 4e-3, "yy": 3e-3, "zz": 2e-3,
                                                           "xy": 1e-4})  # fmt: skip


def random_dh(seed: int, n: int, convention: str) -> dict:
    rng = np.random.default_rng(seed)
    links = []
    for i in range(n):
        links.append({
            "type": "prismatic" if i % 3 == 2 else "revolute",
            "a": float(rng.normal()), "d": float(rng.normal()), "alpha": float(rng.normal()),
            "offset": float(rng.normal()), "mass": float(rng.uniform(0.5, 3.0)),
            "com": rng.normal(size=3).tolist(),
            "inertia": {"xx": 0.3, "yy": 0.4, "zz": 0.5, "xy": 0.01, "xz": -0.02, "yz": 0.03},
            "armature": float(rng.uniform(0.0, 0.3)),
        })  # fmt: skip
    return {"convention": convention, "gravity": rng.normal(size=3).tolist(), "links": links}


CHAINS = {
    "puma560": load_chain(resolve_description("puma560")),
    "panda": load_chain(resolve_description("panda")),
    "random_standard": chain_from_dh(random_dh(1, 5, "standard")),
    "random_modified": chain_from_dh(random_dh(2, 4, "modified")),
}


def pinocchio_reference(chain, theta, q, dq, ddq):
    """M, C, G, τ and the 10-per-joint regressor from pinocchio, for θ's inertials."""
    model = to_pinocchio(chain)
    for j in range(chain.n):
        params = theta[PARAMETERS_PER_JOINT * j : PARAMETERS_PER_JOINT * j + 10]
        model.inertias[j + 1] = pinocchio_inertia(params)
    model.armature = theta[PARAMETERS_PER_JOINT - 1 :: PARAMETERS_PER_JOINT].copy()
    data = model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    C = pin.computeCoriolisMatrix(model, data, q, dq).copy()
    G = pin.computeGeneralizedGravity(model, data, q).copy()
    tau = pin.rnea(model, data, q, dq, ddq).copy()
    Y = pin.computeJointTorqueRegressor(model, data, q, dq, ddq).copy()
    return M, C, G, tau, Y


vector = st.floats(-2.5, 2.5, allow_nan=False)


@pytest.mark.parametrize("code", ["generic", "generated C"])
@pytest.mark.parametrize("name", sorted(CHAINS))
@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_the_compiled_chain_agrees_with_pinocchio(name, code, data):
    chain = CHAINS[name]
    n = chain.n
    q, dq, ddq = (np.array(data.draw(st.lists(vector, min_size=n, max_size=n))) for _ in range(3))
    theta = chain.theta(FLANGE_LOAD if data.draw(st.booleans()) else None)
    md = chain.model_data(chain_code.load(chain).addresses if code == "generated C" else None)
    M_ref, C_ref, G_ref, tau_ref, Y_ref = pinocchio_reference(chain, theta, q, dq, ddq)
    scale = max(1.0, np.abs(tau_ref).max(), np.abs(M_ref).max())
    M = dynamics.mass_matrix(CHAIN_ID, q, theta, md)
    np.testing.assert_allclose(M, M_ref, atol=1e-10 * scale)
    assert np.array_equal(M, M.T)
    np.testing.assert_allclose(dynamics.gravity_vector(CHAIN_ID, q, theta, md), G_ref,
                               atol=1e-10 * scale)  # fmt: skip
    np.testing.assert_allclose(dynamics.coriolis_matrix(CHAIN_ID, q, dq, theta, md), C_ref,
                               atol=1e-10 * scale)  # fmt: skip
    np.testing.assert_allclose(dynamics.velocity_torque(CHAIN_ID, q, dq, theta, md), C_ref @ dq,
                               atol=1e-10 * scale)  # fmt: skip
    W = dynamics.regressor_matrix(CHAIN_ID, q, dq, ddq, chain.n_theta, md)
    Y = W[:, : chain.n_theta].reshape(n, n, PARAMETERS_PER_JOINT)
    np.testing.assert_allclose(Y[:, :, :10].reshape(n, 10 * n), Y_ref, atol=1e-10 * scale)
    np.testing.assert_allclose(Y[:, :, 10], np.diag(ddq))  # the armature's columns
    np.testing.assert_allclose(W[:, : chain.n_theta] @ theta, tau_ref, atol=1e-10 * scale)
    # the adaptive laws' products Wᵀ y and W Wᵀ y (the generated code computes them apart)
    y = np.array(data.draw(st.lists(vector, min_size=n, max_size=n)))
    g, u = dynamics.regressor_products(CHAIN_ID, q, dq, ddq, y, chain.n_theta, md)
    np.testing.assert_allclose(g, W.T @ y, atol=1e-10 * scale)
    np.testing.assert_allclose(u, W @ (W.T @ y), atol=1e-10 * scale**2)


def dh_matrix(theta, d, a, alpha, convention):
    def homogeneous(rotation=None, translation=(0.0, 0.0, 0.0)):
        h = np.eye(4)
        h[:3, :3] = np.eye(3) if rotation is None else rotation
        h[:3, 3] = translation
        return h

    rz, tz = homogeneous(rot_z(theta)), homogeneous(translation=(0.0, 0.0, d))
    tx, rx = homogeneous(translation=(a, 0.0, 0.0)), homogeneous(rot_x(alpha))
    return rz @ tz @ tx @ rx if convention == "standard" else rx @ tx @ rz @ tz


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_dh_frames_are_the_product_of_dh_matrices(convention):
    table = random_dh(3, 5, convention)
    chain = chain_from_dh(table)
    q = np.random.default_rng(4).normal(size=chain.n)
    frame = np.eye(4)
    for j, (link, (rotation, position)) in enumerate(
        zip(table["links"], chain.body_placements(q), strict=True)
    ):
        prismatic = link["type"] == "prismatic"
        theta = link["offset"] + (0.0 if prismatic else q[j])
        d = link["d"] + (q[j] if prismatic else 0.0)
        frame = frame @ dh_matrix(theta, d, link["a"], link["alpha"], convention)
        # the DH frame F_j is the body frame B_j followed by link_frames[j]
        link_rotation, link_position = chain.link_frames[j]
        np.testing.assert_allclose(rotation @ link_rotation, frame[:3, :3], atol=1e-12)
        np.testing.assert_allclose(rotation @ link_position + position, frame[:3, 3], atol=1e-12)


def test_the_paper_arm_as_urdf_reproduces_planar2():
    """M, C q̇, G and Y θ of planar2 (absolute angles) from the URDF chain (relative angles):
    q_abs = T q_rel, so M_abs = T⁻ᵀ M_rel T⁻¹ and torques τ_abs = T⁻ᵀ τ_rel."""
    chain = load_chain(resolve_description("planar2"))
    assert chain.source.endswith("planar2.urdf")
    T = np.array([[1.0, 0.0], [1.0, 1.0]])
    T_inv = np.linalg.inv(T)
    md = chain.model_data()
    # Table 1's load σ = 2 (m2 = 2, r2 = 1.5) is a payload on link 2: Δm = 1 kg at 2 m from
    # joint 2, inertia about it 4/3 (2 · 1.5² − 1) − 1 · 2² = 2/3 kg·m²
    load2 = Payload(1.0, np.array([2.0, 0.0, 0.0]), {"zz": 2.0 / 3.0}, link=2)
    theta_abs, _ = parameter_table("planar2", TABLE1)
    rng = np.random.default_rng(5)
    for k, payload in enumerate([None, load2]):
        theta = chain.theta(payload)
        for _ in range(20):
            q_abs, dq_abs, ddq_abs = rng.uniform(-3, 3, size=(3, 2))
            q, dq, ddq = T_inv @ q_abs, T_inv @ dq_abs, T_inv @ ddq_abs
            M = T_inv.T @ dynamics.mass_matrix(CHAIN_ID, q, theta, md) @ T_inv
            h = T_inv.T @ dynamics.velocity_torque(CHAIN_ID, q, dq, theta, md)
            G = T_inv.T @ dynamics.gravity_vector(CHAIN_ID, q, theta, md)
            W = dynamics.regressor_matrix(CHAIN_ID, q, dq, ddq, chain.n_theta, md)
            tau = T_inv.T @ (W[:, : chain.n_theta] @ theta)
            M_ref = dynamics.mass_matrix(0, q_abs, theta_abs[k])
            C_ref = dynamics.coriolis_matrix(0, q_abs, dq_abs, theta_abs[k])
            W_ref = dynamics.regressor_matrix(0, q_abs, dq_abs, ddq_abs, 3)
            np.testing.assert_allclose(M, M_ref, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(h, C_ref @ dq_abs, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(G, 0.0, atol=1e-12)
            np.testing.assert_allclose(tau, W_ref[:, :3] @ theta_abs[k], rtol=1e-12, atol=1e-12)


def chain_scenario(description: str, **changes) -> dict:
    n = load_chain(resolve_description(description)).n
    tree = {
        "robot": {"model": "serial_chain", "description": description,
                  "loads": [{"alpha": [0.0] * (3 * n)}]},
        "initial": {"q": [0.2] * n, "dq": [0.5, -0.4, 0.3, -0.2, 0.6, -0.5, 0.4][:n]},
        "trajectory": {"joints": [{"constant": 0.0}] * n},
        "switching": {"type": "none"},
        "observer": {"type": "none"},
        # pd with zero gains and a constant q_d applies τ = M0 q̈_d = 0
        "controller": {"type": "pd", "kp": 0.0, "kv": 0.0},
        "simulation": {"t_final": 1.0, "dt": 2e-4, "record_dt": 1e-2, "error_bound": 100.0},
    }  # fmt: skip
    tree.update(changes)
    return tree


# Integrated here by RK4 over the model's own M, C q̇ and G (a kernel variant per robot would cost
# about 17 s of compiling each); the kernel integrates a chain's plant against pinocchio's in
# test_the_closed_loop_equals_one_written_with_pinocchio
@pytest.mark.parametrize("code", ["generic", "generated C"])
@pytest.mark.parametrize("description", ["puma560", "panda"])
def test_energy_is_conserved_without_input_or_friction(description, code):
    chain = load_chain(resolve_description(description))
    theta = chain.theta(FLANGE_LOAD)
    md = chain.model_data(chain_code.load(chain).addresses if code == "generated C" else None)

    def energy(q, dq):
        kinetic = 0.5 * dq @ dynamics.mass_matrix(CHAIN_ID, q, theta, md) @ dq
        return kinetic + chain.potential_energy(theta, q)

    start = np.array([0.5, -0.4, 0.3, -0.2, 0.6, -0.5, 0.4][: chain.n])
    energies, dq = free_motion_energies(CHAIN_ID, theta, np.full(chain.n, 0.2), start, energy,
                                        5e-4, 1000, md)  # 0.5 s  # fmt: skip
    assert np.abs(dq).max() > 0.5  # it moved: gravity did work against the kinetic energy
    assert np.ptp(energies) < 1e-8 * max(1.0, np.abs(energies).max())


def test_gravity_is_the_gradient_of_the_potential():
    chain = CHAINS["puma560"]
    theta = chain.theta(FLANGE_LOAD)
    q = np.array([0.3, 0.7, -1.1, 0.4, 0.9, -0.2])
    step = 1e-6
    gradient = [(chain.potential_energy(theta, q + step * e) -
                 chain.potential_energy(theta, q - step * e)) / (2 * step)
                for e in np.eye(chain.n)]  # fmt: skip
    G = dynamics.gravity_vector(CHAIN_ID, q, theta, chain.model_data())
    np.testing.assert_allclose(G, gradient, atol=1e-6)


def test_a_payload_adds_its_parameters_to_its_link():
    chain = CHAINS["panda"]
    bare, loaded = chain.theta(), chain.theta(Payload(1.0, np.zeros(3), {}, link="flange"))
    difference = (loaded - bare).reshape(chain.n, PARAMETERS_PER_JOINT)
    assert np.all(difference[:-1] == 0.0)
    # a point mass at the flange (0.107 m along link 7's z): m, m c, m (c²I − c cᵀ)
    np.testing.assert_allclose(difference[-1, :4], [1.0, 0.0, 0.0, 0.107], atol=1e-15)
    np.testing.assert_allclose(difference[-1, 4:10], [0.107**2, 0, 0.107**2, 0, 0, 0],
                               atol=1e-15)  # fmt: skip


URDF_HEAD = '<?xml version="1.0"?>\n<robot name="bad"><link name="base"/><link name="a"/>'


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("<robot name='x'><link", "not well-formed XML"),
        (URDF_HEAD + '<joint name="j" type="floating"><parent link="base"/><child link="a"/>'
         "</joint></robot>", "unsupported joint type"),
        (URDF_HEAD + '<joint name="j" type="planar"><parent link="base"/><child link="a"/>'
         '<axis xyz="0 0 1"/></joint></robot>', "unsupported joint type"),
    ],
)  # fmt: skip
def test_a_bad_urdf_is_a_one_line_input_error(tmp_path, text, message):
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    with pytest.raises(InputError, match=message) as info:
        chain_from_urdf(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_a_branching_urdf_is_refused(tmp_path):
    joint = (
        '<joint name="{0}" type="revolute"><parent link="base"/><child link="{0}l"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
    )
    inertial = (
        '<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>'
    )
    links = "".join(f'<link name="{n}l">{inertial}</inertial></link>' for n in "ab")
    path = tmp_path / "tree.urdf"
    path.write_text(f'<robot name="t"><link name="base"/>{links}{joint.format("a")}'
                    f'{joint.format("b")}</robot>')  # fmt: skip
    with pytest.raises(InputError, match="not a serial chain"):
        chain_from_urdf(path)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"loads": [{"alpha": [0.0] * 18, "payload": {"mass": 1.0, "link": 9}}]},
         "loads.0.payload.link: PUMA 560 has links 1 … 6, not 9"),
        ({"loads": [{"alpha": [0.0] * 6}]}, "loads.0.alpha: needs 3n = 18 values"),
        ({"loads": [{"alpha": [0.0] * 18, "payload": {"mass": -1.0}}]}, "loads.0.payload.mass"),
        ({"loads": [{"alpha": [0.0] * 18, "payload": {"mass": 1.0, "com": [0, 0]}}]},
         "loads.0.payload: com: needs 3 values"),
        ({"loads": [{"alpha": [0.0] * 18, "m1": 1.0}]}, "unknown field 'm1'"),
        ({"description": "nosuch"}, "neither a shipped robot"),
        ({"description": "/nonexistent/robot.urdf"}, "file not found"),
    ],
)  # fmt: skip
def test_bad_chain_scenarios_name_the_field(change, message):
    tree = chain_scenario("puma560")
    tree["robot"] = {**tree["robot"], **change}
    with pytest.raises(InputError, match=message.replace("(", r"\(")):
        scenario_from_dict(tree, "s.yaml")


def test_a_description_on_a_hand_written_model_is_refused():
    from tests.conftest import CONFIGS

    from robtrack.scenario import read_yaml

    tree = read_yaml(CONFIGS / "case1.yaml")
    tree["robot"]["description"] = "puma560"
    with pytest.raises(InputError, match="only the serial_chain model"):
        scenario_from_dict(tree)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"convention": "craig", "links": [{}]}, "convention"),
        ({"convention": "standard", "links": []}, "links: needs a non-empty list"),
        ({"convention": "standard", "links": [{"type": "spherical"}]},
         "links.0.type: unsupported joint type"),
        ({"convention": "standard", "links": [{"mass": math.nan}]}, "links.0.mass"),
        ({"convention": "standard", "links": [{"inertia": {"xx": -1.0}}]},
         "links.0.inertia: not positive semi-definite"),
        ({"convention": "standard", "links": [{"limits": [1.0, -1.0]}]}, "links.0.limits"),
        ({"convention": "standard", "links": [{"lenght": 1.0}]}, "links.0.lenght: unknown field"),
    ],
)  # fmt: skip
def test_bad_dh_tables_name_the_field(table, message):
    with pytest.raises(InputError, match=message):
        chain_from_dh(table, "robot.yaml")


def test_a_relative_description_is_read_beside_the_scenario(tmp_path):
    import yaml

    from robtrack.scenario import load_scenario

    (tmp_path / "arm.yaml").write_text(yaml.safe_dump(random_dh(6, 3, "standard")))
    tree = chain_scenario("puma560")
    tree["robot"] = {"model": "serial_chain", "description": "arm.yaml",
                     "loads": [{"alpha": [0.0] * 9}]}  # fmt: skip
    tree["initial"] = {"q": [0.0] * 3}
    tree["trajectory"] = {"joints": [{"constant": 0.0}] * 3}
    # a JSON round trip gives every repeated list its own copy (PyYAML would write aliases)
    (tmp_path / "scenario.yaml").write_text(yaml.safe_dump(json.loads(json.dumps(tree))))
    sc = load_scenario(tmp_path / "scenario.yaml")
    assert sc.robot.description == str(tmp_path / "arm.yaml")
    assert sc.robot.joints == 3


def test_the_closed_loop_equals_one_written_with_pinocchio():
    """The PUMA's Theorem 1 loop (observer, payload switches) against benchmarks/chain_loop.py,
    which shares the scenario's numbers but none of robtrack's dynamics or law code."""
    import sys

    from tests.conftest import ROOT

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from chain_loop import PinocchioLoop
    from reference_loop import rk4
    from robtrack.scenario import load_scenario
    from robtrack.simulation import build_system, simulate

    horizon = 0.06
    sc = load_scenario(ROOT / "configs" / "puma560.yaml",
                       [f"simulation.t_final={horizon}", "switching.mean_dwell=0.02"])  # fmt: skip
    system = build_system(sc)
    result = simulate(sc, system)
    assert len(system.switching.switch_steps) >= 2
    _, errors, _ = rk4(
        PinocchioLoop(sc, system), horizon, sc.simulation.dt, sc.simulation.record_dt
    )
    np.testing.assert_allclose(result.trace.e, errors, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["puma560", "panda"])
def test_the_shipped_chain_configs_validate_and_solve_p(name):
    from tests.conftest import CONFIGS

    from robtrack.scenario import load_scenario
    from robtrack.simulation import build_system

    sc = load_scenario(CONFIGS / f"{name}.yaml")
    chain = sc.robot.chain
    q0 = np.asarray(sc.initial.q)
    assert np.all((chain.lower < q0) & (q0 < chain.upper))
    system = build_system(sc)
    assert system.P.shape == (2 * chain.n, 2 * chain.n)
    assert system.p_check.feasible and system.p_check.margin > 0.3
    # the trajectory stays inside the joint limits
    times = np.linspace(0.0, 20.0, 2001)
    tr = system.trajectory
    qd = tr.offset + (tr.amplitude[None] * np.sin(tr.frequency[None] * times[:, None, None]
                                                   + tr.phase[None])).sum(axis=2)  # fmt: skip
    assert np.all((chain.lower < qd) & (qd < chain.upper))


def test_a_bad_urdf_in_a_scenario_is_one_line_on_stderr_and_exit_2(tmp_path):
    """urdfdom's own C++ messages on stderr are silenced; robtrack's one line names the file."""
    import subprocess
    import sys

    from tests.conftest import CONFIGS

    (tmp_path / "bad.urdf").write_text("<robot name='x'><link")
    text = (CONFIGS / "puma560.yaml").read_text().replace("description: puma560",
                                                           "description: bad.urdf")  # fmt: skip
    (tmp_path / "s.yaml").write_text(text)
    command = [sys.executable, "-m", "robtrack", "run", str(tmp_path / "s.yaml"), "--out",
               str(tmp_path / "out")]  # fmt: skip
    proc = subprocess.run(command, capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1, proc.stderr
    assert f"{tmp_path / 'bad.urdf'}: line 1: not well-formed XML" in proc.stderr
    assert not (tmp_path / "out").exists()


URDF_ARM = """<?xml version="1.0"?>
<robot name="twisted">
  <link name="base"/>
  {links}
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.3 -0.2 0.5"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="10"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.4 0.1 0.0" rpy="-0.7 0.1 0.2"/><axis xyz="0.3 0.5 0.8"/>
    <limit lower="-3" upper="3" effort="100" velocity="10"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.0 0.3 0.1" rpy="0.0 0.4 0.0"/><axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="100" velocity="1"/></joint>
  <joint name="tool_mount" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0.05 0.0 0.2" rpy="0.1 0.2 0.3"/></joint>
  <joint name="j4" type="revolute"><parent link="tool"/><child link="l4"/>
    <origin xyz="0.0 0.0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="100" velocity="10"/></joint>
</robot>
"""


def test_a_urdf_chain_agrees_with_pinocchios_own_model_of_the_file(tmp_path):
    """The URDF importer (placements, unaligned axes, a prismatic joint, a fixed joint merged
    into its parent) against pinocchio's model built from the same file."""
    rng = np.random.default_rng(7)
    links = []
    for name in ("l1", "l2", "l3", "tool", "l4"):
        mass = rng.uniform(0.5, 2.0)
        x, y, z = rng.uniform(-0.2, 0.2, size=3)
        links.append(
            f'<link name="{name}"><inertial><origin xyz="{x} {y} {z}" rpy="0.1 0.2 0.3"/>'
            f'<mass value="{mass}"/><inertia ixx="0.05" ixy="0.001" ixz="0.002" iyy="0.04" '
            'iyz="0.003" izz="0.03"/></inertial></link>'
        )
    path = tmp_path / "twisted.urdf"
    path.write_text(URDF_ARM.format(links="\n  ".join(links)))
    chain = chain_from_urdf(path)
    assert chain.n == 4 and [j.kind for j in chain.joints].count("prismatic") == 1
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    theta, md = chain.theta(), chain.model_data()
    for _ in range(10):
        q, dq, ddq = rng.uniform(-1.0, 1.0, size=(3, 4))
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(dynamics.mass_matrix(CHAIN_ID, q, theta, md), M, atol=1e-12)
        tau = pin.rnea(model, data, q, dq, ddq)
        W = dynamics.regressor_matrix(CHAIN_ID, q, dq, ddq, chain.n_theta, md)
        np.testing.assert_allclose(W[:, : chain.n_theta] @ theta, tau, atol=1e-11)
        G = pin.computeGeneralizedGravity(model, data, q)
        np.testing.assert_allclose(dynamics.gravity_vector(CHAIN_ID, q, theta, md), G,
                                   atol=1e-11)  # fmt: skip


def test_the_content_hash_follows_the_robot_file(tmp_path):
    """--resume must not reuse a run after the robot's description changed, though the
    scenario's text (which only names the file) did not."""
    import time

    import yaml

    from robtrack.experiment import description_digest
    from robtrack.scenario import load_scenario
    from robtrack.sweep import scenario_hash

    table = random_dh(8, 2, "modified")
    (tmp_path / "arm.yaml").write_text(yaml.safe_dump(table))
    tree = {"robot": {"model": "serial_chain", "description": "arm.yaml",
                      "loads": [{"alpha": [0.0] * 6}]},
            "initial": {"q": [0.0, 0.0]},
            "trajectory": {"joints": [{"constant": 0.0}, {"constant": 0.0}]}}  # fmt: skip
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(tree))
    first = load_scenario(tmp_path / "s.yaml")
    before, digest = scenario_hash(first), description_digest(first)
    time.sleep(0.01)
    table["links"][1]["mass"] += 1.0
    (tmp_path / "arm.yaml").write_text(yaml.safe_dump(table))
    second = load_scenario(tmp_path / "s.yaml")
    assert first.to_yaml() == second.to_yaml()
    assert description_digest(second) != digest and scenario_hash(second) != before


def test_a_prismatic_joint_is_reported_in_metres_and_newtons_with_its_urdf_name(tmp_path):
    """A URDF's joint names label the trace's joints, and a prismatic joint's position, velocity
    and force are in m, m/s and N, in trace.h5, summary.json and on the console."""
    import json

    import h5py
    import yaml
    from tests.test_cli import robtrack

    links = "".join(f'<link name="{name}"><inertial><origin xyz="0.1 0 0" rpy="0 0 0"/>'
                    '<mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" '
                    'izz="0.1"/></inertial></link>'
                    for name in ("l1", "l2", "l3", "tool", "l4"))  # fmt: skip
    (tmp_path / "arm.urdf").write_text(URDF_ARM.format(links=links))
    tree = json.loads(json.dumps(chain_scenario(str(tmp_path / "arm.urdf"))))  # no aliases
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(tree))
    out = tmp_path / "out"
    proc = robtrack("run", tmp_path / "s.yaml", "--out", out, "--no-plots")
    assert proc.returncode == 0, proc.stderr
    line = proc.stdout.splitlines()[0]
    assert " m, " in line and " N, " in line and "rad" in line, line
    summary = json.loads((out / "summary.json").read_text())
    assert summary["joint_names"] == ["j1", "j2", "j3", "j4"]
    assert summary["joint_units"]["position"] == ["rad", "rad", "m", "rad"]
    assert summary["joint_units"]["effort"] == ["N*m", "N*m", "N", "N*m"]
    with h5py.File(out / "trace.h5") as f:
        assert list(f["joint_name"].asstr()[()]) == ["j1", "j2", "j3", "j4"]
        assert list(f["joint_kind"].asstr()[()])[2] == "prismatic"
        assert list(f["q"].attrs["units_per_joint"]) == ["rad", "rad", "m", "rad"]
        assert f["tau"].attrs["units"] == "N*m | N*m | N | N*m"
        assert f["time"].attrs["units"] == "s"
