"""Screening many candidate tools at once: each tool's Star 2 mapping (the three-step alignment onto it), the
candidate trajectories it gives for a configuration and, optionally, a simulated trial with it, spread over a
process pool on this machine or over a Ray cluster (``pip install ./python[ray]``).

``screen(skill, tools, manipulandum, config)`` returns one dict per tool, in the order given::

    {"tool": 3, "mapped": True, "error": None, "functional_scale": 1.08,
     "t_srctool_subtool": [[...4 x 4...]], "candidates": 72, "simulated": None}

``error`` holds the message when the mapping or the application failed (``mapped`` False, or ``candidates`` 0).
With ``simulate=TASK`` each tool also runs one simulated trial of that task (TRI-STAR, perfect perception, on the
UR5e), and ``simulated`` holds ``{"success", "metrics"}``: the simulation scores a trial by the objects' features
(strike face, cavity, blade edge, ...), so the tool and the manipulandum must then be mesh files with their
sidecars (``<stem>.ron``, docs/formats.md) beside them; an array mesh gets ``{"success": False, "error": ...}``.

Every executor gives the same results for the same inputs: each job is deterministic and independent.
"""

from __future__ import annotations

import os
import tempfile
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

__all__ = ["screen", "screen_one"]


def _scenario(task: str, tool: str, manipulandum: str, folder: str) -> str:
    path = os.path.join(folder, "screen.ron")
    Path(path).write_text(
        "(\n"
        "    version: 1,\n"
        '    name: "screen",\n'
        "    study: star2,\n"
        '    description: "one trial of a screened tool",\n'
        f"    tasks: [{task}],\n"
        f'    objects: files(tool: "{tool}", manipulandum: "{manipulandum}"),\n'
        '    robot: shipped("ur5e"),\n'
        "    perception: [perfect],\n"
        "    methods: [tri_star],\n"
        "    trials: 1,\n"
        "    seed: 2021,\n"
        ")\n"
    )
    return path


def screen_one(index: int, skill, tool, manipulandum, config, range_step_deg: float = 5.0,
               simulate: Optional[str] = None) -> Dict[str, Any]:
    """One tool's result (module docs); what every executor runs."""
    import tristar

    out: Dict[str, Any] = {"tool": index, "mapped": False, "error": None, "functional_scale": None,
                           "t_srctool_subtool": None, "candidates": 0, "simulated": None}
    try:
        sub = tristar.substitute(skill, tool, manipulandum)
    except (ValueError, RuntimeError) as e:
        out["error"] = str(e)
        return out
    out.update(mapped=True, functional_scale=sub.functional_scale, t_srctool_subtool=sub.t_srctool_subtool.tolist())
    try:
        out["candidates"] = len(skill.apply(config, range_step_deg=range_step_deg, substitution=sub))
    except (ValueError, RuntimeError) as e:
        out["error"] = str(e)
    if simulate is not None:
        if not all(isinstance(m, (str, os.PathLike)) for m in (tool, manipulandum)):
            out["simulated"] = {"success": False, "metrics": {},
                                "error": "simulation needs mesh files with their sidecars, not arrays"}
            return out
        with tempfile.TemporaryDirectory() as folder:
            scenario = _scenario(simulate, os.path.abspath(tool), os.path.abspath(manipulandum), folder)
            try:
                trials = tristar.simulate(scenario)
                out["simulated"] = {"success": bool(trials and trials[0]["success"]),
                                    "metrics": trials[0]["metrics"] if trials else {}}
            except (ValueError, RuntimeError) as e:
                out["simulated"] = {"success": False, "metrics": {}, "error": str(e)}
    return out


def _have_ray() -> bool:
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def screen(skill, tools: Sequence[Any], manipulandum, config, *, executor: str = "auto",
           workers: Optional[int] = None, range_step_deg: float = 5.0,
           simulate: Optional[str] = None) -> List[Dict[str, Any]]:
    """Screens ``tools`` (meshes: paths, arrays or trimesh objects) as substitutes for ``skill``'s tool acting on
    ``manipulandum`` at ``config`` (module docs).

    ``executor``: ``"ray"`` (a Ray cluster: the one ``ray.init`` connected to, else a local one of ``workers``
    CPUs), ``"process"`` (a pool of ``workers`` processes, default the CPU count), ``"serial"``, or ``"auto"``: Ray
    when it is installed and initialised, else the process pool."""
    jobs = [(i, skill, t, manipulandum, config, range_step_deg, simulate) for i, t in enumerate(tools)]
    if executor == "auto":
        executor = "process"
        if _have_ray():
            import ray

            if ray.is_initialized():
                executor = "ray"
    if executor == "serial":
        return [screen_one(*j) for j in jobs]
    if executor == "process":
        # spawn, not fork: the parent's thread pools do not survive a fork
        with ProcessPoolExecutor(max_workers=workers or os.cpu_count(), mp_context=get_context("spawn")) as pool:
            return list(pool.map(screen_one, *zip(*jobs))) if jobs else []
    if executor == "ray":
        if not _have_ray():
            raise ValueError("executor='ray' needs Ray: pip install ./python[ray]")
        import ray

        started = False
        if not ray.is_initialized():
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
            started = True
        try:
            remote = ray.remote(screen_one)
            return ray.get([remote.remote(*j) for j in jobs])
        finally:
            if started:
                ray.shutdown()
    raise ValueError(f"executor: expected 'auto', 'ray', 'process' or 'serial', got {executor!r}")
