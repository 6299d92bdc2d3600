"""The tutorial's steps (docs/tutorial.md) from Python: learn, apply, substitute, an arm's kinematics, a plan on
it, and a scenario in the simulation; meshes from files and from arrays; the errors."""

from pathlib import Path

import numpy as np
import pytest

import tristar

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "models"


def read_obj(path):
    """An OBJ's vertices and triangles, as trimesh or Open3D would hand them over."""
    v, f = [], []
    for line in Path(path).read_text().splitlines():
        parts = line.split()
        if parts and parts[0] == "v":
            v.append([float(x) for x in parts[1:4]])
        elif parts and parts[0] == "f":
            f.append([int(x.split("/")[0]) - 1 for x in parts[1:4]])
    return np.array(v), np.array(f)


@pytest.fixture(scope="module")
def knocking():
    return tristar.Skill.learn(MODELS / "demos/knocking", tool_mesh=MODELS / "objects/gavel.obj",
                               manipulandum_mesh=MODELS / "objects/gavel_target.obj")


def test_learn_save_load(knocking, tmp_path):
    assert knocking.category == "NonPoseBased"
    assert (knocking.tool, knocking.manipulandum) == ("gavel", "gavel_target")
    knocking.save(tmp_path / "knocking.ron")
    again = tristar.Skill.load(tmp_path / "knocking.ron")
    assert again.category == "NonPoseBased"
    pushing = tristar.Skill.learn(MODELS / "demos/pushing")
    assert pushing.category == "InfiniteGoal"


def test_apply_gives_one_candidate_per_contact_pose(knocking):
    config = tristar.TaskConfig.load(ROOT / "fixtures/configs/knocking.ron")
    candidates = knocking.apply(config, range_step_deg=5)
    assert len(candidates) == 60
    for c in candidates:
        assert c.poses.shape[1] == 7 and len(c.components) == len(c.poses)
        assert "functional" in c.components
        assert c.t_tool_man.shape == (4, 4)
    # a configuration built from a matrix is the same configuration
    again = tristar.TaskConfig(config.start)
    assert np.allclose(again.start, config.start) and np.allclose(again.goal, config.start)
    assert len(knocking.apply(again, range_step_deg=5)) == 60


def test_poses_cross_as_matrices_or_vectors():
    t = tristar.pose_matrix([0.1, -0.2, 0.3, 0.0, 0.0, np.sin(0.35), np.cos(0.35)])
    assert np.allclose(t[:3, :3] @ t[:3, :3].T, np.eye(3))
    assert np.allclose(tristar.pose_matrix(tristar.pose_vector(t)), t)
    for angle in [0.0, 1.0, 3.1, -2.5]:
        axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
        q = np.concatenate([axis * np.sin(angle / 2), [np.cos(angle / 2)]])
        m = tristar.pose_matrix(np.concatenate([[0, 0, 0], q]))
        assert np.allclose(tristar.pose_matrix(tristar.pose_vector(m)), m)
    with pytest.raises(ValueError, match="4, 4"):
        tristar.pose_vector(np.zeros(6))


def test_substitute_from_files_and_from_arrays(knocking, tmp_path):
    tool, block = MODELS / "objects/mallet.obj", MODELS / "objects/wood_block.obj"
    sub = tristar.substitute(knocking, tool, block)
    assert sub.t_srctool_subtool.shape == (4, 4) and sub.functional_scale > 0
    from_arrays = tristar.substitute(knocking, read_obj(tool), read_obj(block))
    assert np.allclose(from_arrays.t_srctool_subtool, sub.t_srctool_subtool, atol=1e-9)
    sub.save(tmp_path / "mallet.ron")
    config = tristar.TaskConfig.load(ROOT / "fixtures/configs/knocking.ron")
    mapped = knocking.apply(config, range_step_deg=5, substitution=tristar.Substitution.load(tmp_path / "mallet.ron"))
    assert mapped and all("functional" in c.components for c in mapped)


def test_arm_kinematics_round_trip():
    arm = tristar.Arm.shipped("ur5e")
    assert arm.joint_names[0] == "shoulder_pan_joint" and len(arm.home) == 6
    tip = arm.fk(arm.home)
    solutions = arm.ik(tip)
    assert solutions, "the home configuration's own pose is reachable"
    assert any(np.allclose(q, arm.home, atol=1e-6) for q in solutions)
    for q in solutions:
        assert np.allclose(arm.fk(q), tip, atol=1e-6)
    same = tristar.Arm.from_urdf(MODELS / "robots/ur5e.urdf", "base_link", "tool0", base_pose=arm.base_pose)
    assert np.allclose(same.fk(arm.home), tip, atol=1e-9)
    assert arm.ik(tristar.pose_matrix([5.0, 0, 0, 0, 0, 0, 1])) == []


def test_plan_on_an_arm(knocking):
    config = tristar.TaskConfig.load(ROOT / "fixtures/configs/knocking.ron")
    arm = tristar.Arm.shipped("ur5e")
    # the tutorial's grasp: the gavel's handle 0.15 m out from the flange, as `--grasp 0,0,0.15,1,0,0,0`
    plan = tristar.plan(knocking, config, arm, [0, 0, 0.15, 1, 0, 0, 0], range_step_deg=5)
    assert plan.positions.shape[1] == 6 and len(plan.components) == len(plan.positions)
    assert plan.status in ("full", "partial") and "functional" in plan.components
    far = tristar.TaskConfig([3.0, 0, 0.02, 0, 0, 0, 1])
    with pytest.raises(RuntimeError, match="not executable"):
        tristar.plan(knocking, far, arm, [0, 0, 0.15, 1, 0, 0, 0], range_step_deg=5)


def test_simulate_a_scenario():
    trials = tristar.simulate(ROOT / "fixtures/tutorial/pushing_one_trial.ron")
    assert len(trials) == 2
    ours = [t for t in trials if t["method"] == "TriStar"]
    assert ours and ours[0]["success"] and "translation_error_cm" in ours[0]["metrics"]


def test_errors_carry_the_cli_messages(tmp_path):
    with pytest.raises(ValueError, match="cannot read the skill"):
        tristar.Skill.load(tmp_path / "missing.ron")
    (tmp_path / "bad.ron").write_text("(version: 99)")
    with pytest.raises(ValueError, match="bad.ron"):
        tristar.TaskConfig.load(tmp_path / "bad.ron")
    with pytest.raises(ValueError, match="neither"):
        tristar.Skill.learn(MODELS / "demos/knocking", tool_mesh=MODELS / "objects/gavel.obj")
    with pytest.raises(ValueError, match="outside"):
        tristar.substitute(tristar.Skill.learn(MODELS / "demos/knocking"), (np.zeros((3, 3)), [[0, 1, 5]]),
                           MODELS / "objects/wood_block.obj")


def test_perceive_the_tutorial_views():
    views = [(ROOT / f"fixtures/views/{side}.png", ROOT / f"fixtures/views/{side}.ron") for side in ("left", "right")]
    depth = tristar.read_depth(views[0][0])
    assert depth.ndim == 2 and np.isnan(depth).any() and np.nanmax(depth) < 5.0
    objects, not_found = tristar.perceive(views, {"block": MODELS / "objects/gavel_target.obj",
                                                  "duck": MODELS / "objects/duck.obj"})
    assert not_found == ["duck"] and len(objects) == 2
    block = next(o for o in objects if o.get("name") == "block")
    truth = tristar.TaskConfig.load(ROOT / "fixtures/configs/knocking.ron").start
    assert np.linalg.norm(block["t_world_object"][:3, 3] - truth[:3, 3]) < 0.005
    assert [round(t) for t in block["equivalent_turns_deg"]] == [90, 180, 270]
