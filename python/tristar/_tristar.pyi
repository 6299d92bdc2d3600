# The native module under `tristar`: plain Python values (poses as 7 floats x, y, z, qx, qy, qz, qw; lists of
# floats); `tristar/__init__.py` wraps it with NumPy. Use `tristar`, not this module.
from typing import List, Optional, Sequence, Tuple, Union

Pose7 = Sequence[float]
Mesh = Union[str, Tuple[Sequence[Sequence[float]], Sequence[Sequence[int]]]]

class TaskConfig:
    def __init__(self, start: Pose7, goal: Optional[Pose7] = ..., circles: Optional[float] = ...,
                 scale: Optional[float] = ..., rotation: Optional[float] = ...) -> None: ...
    @staticmethod
    def load(path: str) -> "TaskConfig": ...
    def save(self, path: str) -> None: ...
    @property
    def start(self) -> List[float]: ...
    @property
    def goal(self) -> List[float]: ...

class Candidate:
    contact_angle: float
    t_tool_man: List[float]
    touch_offset: Optional[float]
    poses: List[List[float]]
    components: List[str]

class Substitution:
    t_srctool_subtool: List[float]
    t_srcman_subman: List[float]
    functional_scale: float
    def save(self, path: str) -> None: ...
    @staticmethod
    def load(path: str) -> "Substitution": ...

class Skill:
    @staticmethod
    def learn(demos: List[str], tool_mesh: Optional[Mesh] = ..., manipulandum_mesh: Optional[Mesh] = ...,
              samples: int = ...) -> "Skill": ...
    @staticmethod
    def load(path: str) -> "Skill": ...
    def save(self, path: str) -> None: ...
    @property
    def category(self) -> str: ...
    @property
    def objects(self) -> Tuple[str, str]: ...
    def apply(self, config: TaskConfig, range_step_deg: float = ...,
              substitution: Optional[Substitution] = ...) -> List[Candidate]: ...

class Arm:
    @staticmethod
    def from_urdf(path: str, base: str, tip: str, base_pose: Optional[Pose7] = ...) -> "Arm": ...
    @staticmethod
    def shipped(name: str, placements: Optional[str] = ...) -> "Arm": ...
    joint_names: List[str]
    home: List[float]
    base_pose: List[float]
    def fk(self, q: Sequence[float]) -> List[float]: ...
    def ik(self, pose: Pose7, seed: Optional[Sequence[float]] = ...) -> List[List[float]]: ...

class Plan:
    joint_names: List[str]
    positions: List[List[float]]
    components: List[str]
    candidate: int
    status: str

def substitute(skill: Skill, tool_mesh: Mesh, manipulandum_mesh: Mesh, samples: int = ...) -> Substitution: ...
def plan(skill: Skill, config: TaskConfig, arm: Arm, grasp: Pose7, range_step_deg: float = ...) -> Plan: ...
def simulate(scenario: str, trials: Optional[int] = ..., models: Optional[str] = ...) -> List[dict]: ...
