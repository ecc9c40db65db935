"""A residual that is a linear map of where on the sole the plan is: what a cell's miss is a function of.

In a fixed cell the calibration's miss is a field over the fixture: the believed root point
``p`` (fixture frame) sits off the true one by about ``m(p) = t + A p`` (hand–eye, focal length:
near-affine over the plate), and the blade off the TCP by a constant in the burr frame. So, at
the plan's point ``(x, y)`` [dm] with outward normal ``(n_x, n_y)`` and path curvature ``κ``
[1/cm] (all in the observation of a task with ``observe_plan``), each residual component is
linear in a few features of the plan (:data:`FEATURES`):

| component | features | why |
|---|---|---|
| offset (normal) | 1, n_x, n_y, n_x x, n_x y, n_y x, n_y y | ``n · m(p)``, plus the TCP error along the normal |
| height | 1, x, y | the plate's and the camera's height miss, a plane over the fixture |
| tilt about the tangent, the normal | 1 | the blade's tilt is a constant of the tool |
| turn about z | 1, κ (1, n_x, n_y, n_x x, n_x y, n_y x, n_y y) | a tangential miss ``τ · m(p)`` turns the edge by
``κ τ · m(p)`` on a curve |

The action is ``a = clip(W φ(o), -1, 1)`` per component, in the env's action units; with all
weights zero it is the zero residual (on ``force-control``: the controller alone). Fitted to
the privileged correction's own actions by least squares, this family explains its normal
offset with R² 0.996 and its turn with 0.86 on held-out soles of a severe cell (cell 2).

On disk it is an agent folder like any other (:mod:`~deburr_env.residual.safe_agent`):
``agent.json`` with ``algo`` ``"plan-map"`` and ``policy.safetensors`` holding one float64
tensor of weights per component; nothing in them is executed.
"""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.envs.arguments import ACTION_COMPONENTS, RESIDUAL_COMPONENTS
from deburr_env.exceptions import ConfigError, WeightsError

import numpy as np
from numpy.typing import NDArray

__all__ = ["ALL_FEATURES", "FEATURES", "PLAN_MAP_ALGO", "PlanMap", "plan_features"]

PLAN_MAP_ALGO = "plan-map"
_NORMAL_TERMS = ("1", "nx", "ny", "nx*x", "nx*y", "ny*x", "ny*y")
#: Residual component -> names of its features (see the module's table).
FEATURES: dict[str, tuple[str, ...]] = {
    "tilt_tangent": ("1",), "tilt_normal": ("1",),
    "turn": ("1", *(f"k*{t}" if t != "1" else "k" for t in _NORMAL_TERMS)),
    "offset": _NORMAL_TERMS, "height": ("1", "x", "y"),
}
#: The observation blocks the features read (a task with ``observe_plan``).
_BLOCKS = ("plan_position_dm", "plan_normal", "curvature_per_cm")


#: Every feature, in the order :func:`plan_features` fills them.
ALL_FEATURES = (*_NORMAL_TERMS, "x", "y", "k", *(f"k*{t}" for t in _NORMAL_TERMS[1:]))


def plan_features(x: float, y: float, nx: float, ny: float, k: float,
                  out: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Every feature of :data:`ALL_FEATURES` at a plan point ``(x, y)`` [dm], normal ``(nx, ny)``, curvature ``k``
    [1/cm], written into ``out`` when given."""
    f = np.empty(len(ALL_FEATURES)) if out is None else out
    f[:7] = (1.0, nx, ny, nx * x, nx * y, ny * x, ny * y)
    f[7:10] = (x, y, k)
    np.multiply(f[1:7], k, out=f[10:16])
    return f


@dataclass
class PlanMap:
    """``a = clip(W φ(o), -1, 1)``: a linear map of the plan's features to each action component.

    Attributes:
        components: The residual components of the action, in its order (names of :data:`RESIDUAL_COMPONENTS`).
        weights: Component name -> weights of its features (:data:`FEATURES`), in action units.
        slices: The observation's blocks the features read: name -> (start, stop).
        obs_size: Length of the observation vector.
    """

    components: tuple[str, ...]
    weights: dict[str, NDArray[np.float64]]
    slices: dict[str, tuple[int, int]]
    obs_size: int

    def __post_init__(self) -> None:
        for name in self.components:
            w = np.asarray(self.weights.get(name, ()), np.float64)
            if w.shape != (len(FEATURES[name]),) or not np.isfinite(w).all():
                raise WeightsError(f"plan map: the {name} weights must be {len(FEATURES[name])} finite numbers "
                                   f"({', '.join(FEATURES[name])}), got shape {w.shape}")
            self.weights[name] = w
        missing = set(_BLOCKS) - set(self.slices)
        if missing:
            raise WeightsError(f"plan map: the observation blocks {sorted(missing)} are not located; a plan map "
                               "needs a task with observe_plan=True")
        # One dense matrix over every feature, zeros where a component does not read one: a step is one product.
        self._matrix = np.zeros((len(self.components), len(ALL_FEATURES)))
        for i, name in enumerate(self.components):
            self._matrix[i, [ALL_FEATURES.index(t) for t in FEATURES[name]]] = self.weights[name]
        self._f = np.zeros(len(ALL_FEATURES))
        self._a = np.zeros(len(self.components))

    @classmethod
    def zeros(cls, env) -> PlanMap:
        """The zero map for ``env`` (its action components and observation layout): the zero residual."""
        core = env.unwrapped
        if not getattr(core, "observe_plan", False):
            raise ConfigError("a plan map reads where on the sole the plan is: make the env with observe_plan=True "
                              "(SoleDeburrCellTypical-v3, SoleDeburrCellSevere-v3)")
        components = tuple(RESIDUAL_COMPONENTS[i] for i in ACTION_COMPONENTS[core.action_mode])
        s = core.observation_structure
        return cls(components, {c: np.zeros(len(FEATURES[c])) for c in components},
                   {b: (s[b].start, s[b].stop) for b in _BLOCKS}, int(core.observation_space.shape[0]))

    @property
    def size(self) -> int:
        """Number of weights."""
        return sum(len(FEATURES[c]) for c in self.components)

    def vector(self) -> NDArray[np.float64]:
        """Every weight in one vector (the components in action order)."""
        return np.concatenate([self.weights[c] for c in self.components])

    def with_vector(self, theta: NDArray[np.float64]) -> PlanMap:
        """The same map with the weights of ``theta`` (as :meth:`vector` lays them out)."""
        theta = np.asarray(theta, np.float64)
        if theta.shape != (self.size,):
            raise ConfigError(f"a plan map of this task has {self.size} weights, got {theta.shape}")
        cuts = np.cumsum([len(FEATURES[c]) for c in self.components])[:-1]
        return PlanMap(self.components, dict(zip(self.components, np.split(theta, cuts))), dict(self.slices),
                       self.obs_size)

    def features(self, obs: NDArray[np.float32]) -> NDArray[np.float64]:
        """The features of one observation vector (:data:`ALL_FEATURES`; a view of a buffer reused each call)."""
        s = self.slices
        p, n = s["plan_position_dm"][0], s["plan_normal"][0]
        return plan_features(float(obs[p]), float(obs[p + 1]), float(obs[n]), float(obs[n + 1]),
                             float(obs[s["curvature_per_cm"][0]]), out=self._f)

    def __call__(self, obs) -> NDArray[np.float32]:
        state = obs["state"] if isinstance(obs, dict) else obs
        state = np.asarray(state)
        if state.shape != (self.obs_size,):
            raise ConfigError(f"observation of shape {state.shape} for a plan map of a {self.obs_size}-long one")
        np.matmul(self._matrix, self.features(state), out=self._a)
        return np.clip(self._a, -1.0, 1.0, out=self._a).astype(np.float32)  # the one array handed out

    # The SB3-like face the safe agent calls.
    def predict(self, obs, deterministic: bool = True):
        """``(action, None)``, as a Stable-Baselines3 policy answers."""
        return self(obs), None

    def set_training_mode(self, mode: bool) -> None:
        """Nothing to switch: the map has no layers that train differently."""
