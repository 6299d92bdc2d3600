"""tristar.batch.screen: 20 generated hammers screened as substitutes for the gavel, serially, over a process
pool and over a local Ray cluster of 2 workers, with the same results; one shipped tool also simulated."""

from pathlib import Path

import numpy as np
import pytest

import tristar
from tristar.batch import screen

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "models"


def box(lo, hi):
    """A box's 8 corners and 12 outward triangles."""
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    v = np.array([[x, y, z] for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)], dtype=float)
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return v, f


def hammer(rng):
    """A handle along z and a head across it at the top, of random proportions."""
    length, section = rng.uniform(0.2, 0.32), rng.uniform(0.018, 0.03)
    head_len, head_sec = rng.uniform(0.07, 0.14), rng.uniform(0.025, 0.045)
    hv, hf = box((-section / 2, -section / 2, 0.0), (section / 2, section / 2, length))
    kv, kf = box((-head_len / 2, -head_sec / 2, length), (head_len / 2, head_sec / 2, length + head_sec))
    v = np.vstack([hv, kv])
    v -= (v.min(axis=0) + v.max(axis=0)) / 2  # centred on its box, as the shipped meshes
    return v, np.vstack([hf, kf + len(hv)])


@pytest.fixture(scope="module")
def setup():
    skill = tristar.Skill.learn(MODELS / "demos/knocking", tool_mesh=MODELS / "objects/gavel.obj",
                                manipulandum_mesh=MODELS / "objects/gavel_target.obj")
    config = tristar.TaskConfig.load(ROOT / "fixtures/configs/knocking.ron")
    rng = np.random.default_rng(7)
    return skill, [hammer(rng) for _ in range(20)], config


def test_a_process_pool_gives_the_serial_results(setup):
    skill, tools, config = setup
    serial = screen(skill, tools, MODELS / "objects/gavel_target.obj", config, executor="serial")
    assert [r["tool"] for r in serial] == list(range(20))
    assert sum(r["mapped"] for r in serial) >= 15, [r["error"] for r in serial]
    assert all(r["candidates"] > 0 for r in serial if r["mapped"] and r["error"] is None)
    pooled = screen(skill, tools, MODELS / "objects/gavel_target.obj", config, executor="process", workers=2)
    assert pooled == serial


def test_a_local_ray_cluster_of_two_workers_gives_the_serial_results(setup):
    ray = pytest.importorskip("ray")
    skill, tools, config = setup
    serial = screen(skill, tools, MODELS / "objects/gavel_target.obj", config, executor="serial")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        assert screen(skill, tools, MODELS / "objects/gavel_target.obj", config) == serial  # auto: Ray
    finally:
        ray.shutdown()


def test_a_shipped_tool_is_also_simulated(setup):
    skill, tools, config = setup
    [mallet, arrays] = screen(skill, [MODELS / "objects/mallet.obj", tools[0]], MODELS / "objects/wood_block.obj",
                              config, executor="serial", simulate="knocking")
    assert mallet["mapped"] and mallet["simulated"]["success"], mallet
    assert "contact_error_mm" in mallet["simulated"]["metrics"]
    assert arrays["simulated"]["error"].startswith("simulation needs mesh files")
