"""TRI-STAR tool use from Python: learn a skill from demonstrations, apply it to new configurations, map it onto
substitute tools and manipulanda, plan it on an arm, and run the simulation's scenarios.

Conventions, once for the whole package:

* **Poses** are NumPy arrays, either a ``(4, 4)`` homogeneous matrix or a ``(7,)`` vector ``x, y, z, qx, qy, qz, qw``
  (metres; a unit quaternion, vector part first). Functions take either and return ``(4, 4)`` matrices, except
  where a list of many poses is returned, as an ``(N, 7)`` array. Frames are named ``t_a_b``: the pose of b in a;
  the world frame is the table frame (z up, the table top at z = 0).
* **Configurations** are ``(n,)`` arrays of joint values (rad or m), base to tip; joint trajectories ``(N, n)``.
* **Meshes** are a path (OBJ, PLY, STL), a ``(vertices, faces)`` pair of ``(V, 3)`` float and ``(F, 3)`` int arrays,
  or any object with ``.vertices`` and ``.faces`` (a ``trimesh.Trimesh``; for Open3D pass
  ``(np.asarray(m.vertices), np.asarray(m.triangles))``).
* **Errors**: ``ValueError`` for bad input, ``RuntimeError`` for a valid request that cannot be met (no executable
  candidate, no alignment), with the messages the ``tristar`` command prints.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, List, Optional, Sequence, Union

import numpy as np

from . import _tristar

__all__ = [
    "Arm",
    "batch",
    "Candidate",
    "Plan",
    "Skill",
    "Substitution",
    "TaskConfig",
    "perceive",
    "plan",
    "pose_matrix",
    "pose_vector",
    "read_depth",
    "simulate",
    "substitute",
]

PoseLike = Union[np.ndarray, Sequence[float], Sequence[Sequence[float]]]
MeshLike = Union[str, os.PathLike, tuple, Any]


def pose_vector(pose: PoseLike) -> np.ndarray:
    """A pose as the ``(7,)`` vector ``x, y, z, qx, qy, qz, qw``, from a ``(4, 4)`` matrix or a ``(7,)`` vector."""
    a = np.asarray(pose, dtype=float)
    if a.shape == (7,):
        return a
    if a.shape != (4, 4):
        raise ValueError(f"a pose is a (4, 4) matrix or a (7,) vector x y z qx qy qz qw, got shape {a.shape}")
    r = a[:3, :3]
    if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
        raise ValueError("the pose's rotation block is not a rotation matrix")
    # Shepperd's method: the largest of the four quaternion components first
    t = np.trace(r)
    if t > 0:
        s = 2.0 * np.sqrt(1.0 + t)
        q = [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = [0.0, 0.0, 0.0, (r[k, j] - r[j, k]) / s]
        q[i] = 0.25 * s
        q[j] = (r[j, i] + r[i, j]) / s
        q[k] = (r[k, i] + r[i, k]) / s
    return np.concatenate([a[:3, 3], q])


def pose_matrix(pose: PoseLike) -> np.ndarray:
    """A pose as the ``(4, 4)`` matrix, from a ``(7,)`` vector (normalising its quaternion) or a ``(4, 4)`` matrix."""
    a = np.asarray(pose, dtype=float)
    if a.shape == (4, 4):
        return a
    if a.shape != (7,):
        raise ValueError(f"a pose is a (4, 4) matrix or a (7,) vector x y z qx qy qz qw, got shape {a.shape}")
    x, y, z, w = a[3:] / np.linalg.norm(a[3:])
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, 3] = a[:3]
    return m


def _pose7(pose: PoseLike) -> List[float]:
    return [float(v) for v in pose_vector(pose)]


def _mesh(mesh: MeshLike):
    if isinstance(mesh, (str, os.PathLike)):
        return os.fspath(mesh)
    if hasattr(mesh, "vertices") and hasattr(mesh, "faces"):
        mesh = (mesh.vertices, mesh.faces)
    vertices, faces = mesh
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces, dtype=np.int64)
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"a mesh is (V, 3) vertices and (F, 3) faces, got {v.shape} and {f.shape}")
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise ValueError(f"a face indexes a vertex outside 0..{len(v) - 1}")
    return (v.tolist(), f.tolist())


class TaskConfig:
    """Where the manipulandum is (``start``) and where it should go (``goal``; the start for Non-Pose-Based tasks),
    with the stirring ``circles`` and the writing ``scale`` and ``rotation`` when asked for."""

    def __init__(self, start: PoseLike, goal: Optional[PoseLike] = None, circles: Optional[float] = None,
                 scale: Optional[float] = None, rotation: Optional[float] = None):
        self._inner = _tristar.TaskConfig(_pose7(start), None if goal is None else _pose7(goal), circles, scale,
                                          rotation)

    @classmethod
    def _wrap(cls, inner) -> "TaskConfig":
        c = cls.__new__(cls)
        c._inner = inner
        return c

    @classmethod
    def load(cls, path: Union[str, os.PathLike]) -> "TaskConfig":
        """Reads a configuration file (RON, ``fixtures/configs/*.ron``)."""
        return cls._wrap(_tristar.TaskConfig.load(os.fspath(path)))

    def save(self, path: Union[str, os.PathLike]) -> None:
        """Writes it as RON, for ``tristar apply --config``."""
        self._inner.save(os.fspath(path))

    def __reduce__(self):
        # pickled as its RON text, for process pools and Ray
        return (_task_config_from_ron, (self._inner.to_ron(),))

    @property
    def start(self) -> np.ndarray:
        """``t_world_man_start``, ``(4, 4)``."""
        return pose_matrix(self._inner.start)

    @property
    def goal(self) -> np.ndarray:
        """``t_world_man_goal``, ``(4, 4)``."""
        return pose_matrix(self._inner.goal)


class Candidate:
    """One candidate tool trajectory: ``poses`` (``(N, 7)``, ``t_world_tool``), the ``components`` each pose
    belongs to (preparation, contact, functional, finishing), the ``contact_angle`` (rad) and ``t_tool_man``."""

    def __init__(self, inner):
        self.contact_angle: float = inner.contact_angle
        self.t_tool_man: np.ndarray = pose_matrix(inner.t_tool_man)
        self.touch_offset: Optional[float] = inner.touch_offset
        self.poses: np.ndarray = np.asarray(inner.poses, dtype=float).reshape(-1, 7)
        self.components: List[str] = list(inner.components)

    def __repr__(self) -> str:
        return f"Candidate(contact_angle={self.contact_angle:.4f}, {len(self.poses)} poses)"


class Substitution:
    """A skill mapped onto a substitute tool and manipulandum: ``t_srctool_subtool``, ``t_srcman_subman``
    (``(4, 4)``) and the ``functional_scale``."""

    def __init__(self, inner):
        self._inner = inner

    @property
    def t_srctool_subtool(self) -> np.ndarray:
        return pose_matrix(self._inner.t_srctool_subtool)

    @property
    def t_srcman_subman(self) -> np.ndarray:
        return pose_matrix(self._inner.t_srcman_subman)

    @property
    def functional_scale(self) -> float:
        return self._inner.functional_scale

    def save(self, path: Union[str, os.PathLike]) -> None:
        """Writes it as RON, for ``tristar apply --substitution``."""
        self._inner.save(os.fspath(path))

    @classmethod
    def load(cls, path: Union[str, os.PathLike]) -> "Substitution":
        return cls(_tristar.Substitution.load(os.fspath(path)))


class Skill:
    """A tool-use skill learned from demonstrations (paper 2.2.1)."""

    def __init__(self, inner):
        self._inner = inner

    @classmethod
    def learn(cls, demos: Union[str, os.PathLike, Sequence[Union[str, os.PathLike]]],
              tool_mesh: Optional[MeshLike] = None, manipulandum_mesh: Optional[MeshLike] = None,
              samples: int = 3000) -> "Skill":
        """Learns from demonstrations: a folder of ``*.ron`` files (in name order) or a list of files. With both
        meshes, the contact areas too (``samples`` points on each, as ``tristar learn``)."""
        if isinstance(demos, (str, os.PathLike)):
            folder = Path(demos)
            if not folder.is_dir():
                raise ValueError(f"{folder}: not a folder of demonstrations")
            files = sorted(str(p) for p in folder.glob("*.ron"))
            if not files:
                raise ValueError(f"{folder}: no *.ron demonstrations")
        else:
            files = [os.fspath(p) for p in demos]
        return cls(_tristar.Skill.learn(files, None if tool_mesh is None else _mesh(tool_mesh),
                                        None if manipulandum_mesh is None else _mesh(manipulandum_mesh), samples))

    @classmethod
    def load(cls, path: Union[str, os.PathLike]) -> "Skill":
        """Reads a skill file (RON, as ``tristar learn`` writes it)."""
        return cls(_tristar.Skill.load(os.fspath(path)))

    def save(self, path: Union[str, os.PathLike]) -> None:
        """Writes the skill as RON."""
        self._inner.save(os.fspath(path))

    def __reduce__(self):
        # pickled as its RON text, for process pools and Ray
        return (_skill_from_ron, (self._inner.to_ron(),))

    @property
    def category(self) -> str:
        """``NonPoseBased``, ``FiniteGoal`` or ``InfiniteGoal`` (paper 2.1.1)."""
        return self._inner.category

    @property
    def tool(self) -> str:
        return self._inner.objects[0]

    @property
    def manipulandum(self) -> str:
        return self._inner.objects[1]

    def apply(self, config: TaskConfig, range_step_deg: float = 1.0,
              substitution: Optional[Substitution] = None) -> List[Candidate]:
        """The candidate tool trajectories for ``config``, one per contact pose (paper 2.2.2); with a
        ``substitution``, of the substitute objects (paper 2.3.2)."""
        sub = None if substitution is None else substitution._inner
        return [Candidate(c) for c in self._inner.apply(config._inner, range_step_deg, sub)]


def _skill_from_ron(text: str) -> Skill:
    return Skill(_tristar.Skill.from_ron(text))


def _task_config_from_ron(text: str) -> TaskConfig:
    return TaskConfig._wrap(_tristar.TaskConfig.from_ron(text))


def substitute(skill: Skill, tool_mesh: MeshLike, manipulandum_mesh: MeshLike, samples: int = 3000) -> Substitution:
    """Star 2: maps ``skill`` onto a substitute tool and manipulandum by the three-step alignment (paper 2.3)."""
    return Substitution(_tristar.substitute(skill._inner, _mesh(tool_mesh), _mesh(manipulandum_mesh), samples))


class Arm:
    """An arm: a URDF chain standing at a base pose in the world (table) frame."""

    def __init__(self, inner):
        self._inner = inner

    @classmethod
    def from_urdf(cls, path: Union[str, os.PathLike], base: str, tip: str,
                  base_pose: Optional[PoseLike] = None) -> "Arm":
        """Any serial chain of a URDF from link ``base`` to link ``tip``."""
        return cls(_tristar.Arm.from_urdf(os.fspath(path), base, tip,
                                          None if base_pose is None else _pose7(base_pose)))

    @classmethod
    def shipped(cls, name: str, placements: Optional[Union[str, os.PathLike]] = None) -> "Arm":
        """A shipped arm (``ur5e``, ``baxter_left_arm``, ``youbot_arm``) at its place by the table."""
        return cls(_tristar.Arm.shipped(name, None if placements is None else os.fspath(placements)))

    @property
    def joint_names(self) -> List[str]:
        return list(self._inner.joint_names)

    @property
    def home(self) -> np.ndarray:
        """The configuration every task starts from."""
        return np.asarray(self._inner.home, dtype=float)

    @property
    def base_pose(self) -> np.ndarray:
        return pose_matrix(self._inner.base_pose)

    def fk(self, q: Sequence[float]) -> np.ndarray:
        """The tip link's pose in the world at configuration ``q``, ``(4, 4)``."""
        return pose_matrix(self._inner.fk([float(v) for v in np.asarray(q, dtype=float)]))

    def ik(self, pose: PoseLike, seed: Optional[Sequence[float]] = None) -> List[np.ndarray]:
        """Every configuration that reaches the tip pose ``pose`` (world frame), nearest ``seed`` (default: home)
        first; empty when none does."""
        s = None if seed is None else [float(v) for v in np.asarray(seed, dtype=float)]
        return [np.asarray(q, dtype=float) for q in self._inner.ik(_pose7(pose), s)]


class Plan:
    """The joint trajectory an arm executes: ``positions`` ``(N, n)`` under ``joint_names``, the component of
    each configuration, the chosen ``candidate`` and the ``status`` (``full`` or ``partial``)."""

    def __init__(self, inner):
        self.joint_names: List[str] = list(inner.joint_names)
        self.positions: np.ndarray = np.asarray(inner.positions, dtype=float)
        self.components: List[str] = list(inner.components)
        self.candidate: int = inner.candidate
        self.status: str = inner.status


def plan(skill: Skill, config: TaskConfig, arm: Arm, grasp: PoseLike, range_step_deg: float = 1.0) -> Plan:
    """The joint trajectory of ``skill`` applied to ``config`` on ``arm`` holding the tool at ``grasp``
    (``t_ee_tool``), by the paper's execution rules. Raises ``RuntimeError`` when no candidate is executable."""
    return Plan(_tristar.plan(skill._inner, config._inner, arm._inner, _pose7(grasp), range_step_deg))


def simulate(scenario: Union[str, os.PathLike], trials: Optional[int] = None,
             models: Optional[Union[str, os.PathLike]] = None) -> List[dict]:
    """Runs a scenario file in the simulation (as ``tristar simulate``): one dict per trial with ``task``,
    ``condition``, ``method``, ``index``, ``success``, ``aborted`` and ``metrics``."""
    return _tristar.simulate(os.fspath(scenario), trials, None if models is None else os.fspath(models))


def read_depth(path: Union[str, os.PathLike], scale: float = 0.001) -> np.ndarray:
    """A depth image (16-bit PNG at ``scale`` metres per unit, or ``.npy``) as an ``(H, W)`` float32 array of
    depths along the optical axis in metres, NaN where nothing was measured."""
    return np.asarray(_tristar.read_depth(os.fspath(path), scale), dtype=np.float32)


def perceive(views: Sequence[tuple], known: dict, depth_scale: float = 0.001, min_depth: float = 0.1,
             max_depth: float = 5.0) -> tuple:
    """The objects on the table in calibrated depth views, as ``tristar perceive``: ``views`` are ``(depth file,
    camera file)`` pairs (PNG or ``.npy``; camera RON or ROS ``camera_info`` YAML with ``t_world_camera``), ``known``
    maps names to meshes. Returns ``(objects, not_found)``: one dict per object, largest first (``points``,
    ``centroid``; for a known one also ``name``, ``t_world_object`` as ``(4, 4)``, ``fitness``, ``inlier_rmse``,
    ``equivalent_turns_deg``), and the known names that fit nothing."""
    pairs = [(os.fspath(d), os.fspath(c)) for d, c in views]
    objects, not_found = _tristar.perceive(pairs, [(n, _mesh(m)) for n, m in known.items()], depth_scale,
                                           min_depth, max_depth)
    for o in objects:
        if "t_world_object" in o:
            o["t_world_object"] = pose_matrix(o["t_world_object"])
        o["centroid"] = np.asarray(o["centroid"])
    return objects, list(not_found)


from . import batch  # noqa: E402  (the batch module uses the classes above)
