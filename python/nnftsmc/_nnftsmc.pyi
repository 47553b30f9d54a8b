"""Type stub of the compiled module ``nnftsmc._nnftsmc`` (checked against it by ``tests/test_stub.py``)."""

from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str
MAX_SEGMENTS: int
TRAJECTORY_COLUMNS: Tuple[str, ...]
# The keys of a state dict, in order (nnftsmc_core::State::KEYS): also a noise model's channels.
STATE_KEYS: Tuple[str, ...]
RECORD: Tuple[Tuple[str, int, str, str, Tuple[str, ...]], ...]
# The core's layouts (nnftsmc_core::layout): (key path, shape, optional) for each value of a scenario's dict
# and of a segment's.
SCENARIO_LAYOUT: Tuple[Tuple[Tuple[str, ...], str, bool], ...]
SEGMENT_LAYOUT: Tuple[Tuple[Tuple[str, ...], str, bool], ...]
CONVERGENCE_THRESHOLD: float

_Vec = Union[Sequence[float], npt.NDArray[np.float64]]
_Gains = Mapping[str, Union[float, Sequence[float]]]

# What `simulate` returns: an array for each series of `RECORD`, in its order (tests/test_stub.py keeps the
# two equal), then the run's status, metrics and gains.
_Record = TypedDict(
    "_Record",
    {
        "t": npt.NDArray[np.float64],
        "position": npt.NDArray[np.float64],
        "velocity": npt.NDArray[np.float64],
        "attitude": npt.NDArray[np.float64],
        "attitude_rate": npt.NDArray[np.float64],
        "position_ref": npt.NDArray[np.float64],
        "attitude_ref": npt.NDArray[np.float64],
        "controller_position_ref": npt.NDArray[np.float64],
        "thrust": npt.NDArray[np.float64],
        "torque": npt.NDArray[np.float64],
        "saturated": npt.NDArray[np.bool_],
        "virtual_control": npt.NDArray[np.float64],
        "disturbance_linear": npt.NDArray[np.float64],
        "disturbance_angular": npt.NDArray[np.float64],
        "position.s": npt.NDArray[np.float64],
        "position.nn_estimate": npt.NDArray[np.float64],
        "position.observer_estimate": npt.NDArray[np.float64],
        "position.eta_hat": npt.NDArray[np.float64],
        "attitude.s": npt.NDArray[np.float64],
        "attitude.nn_estimate": npt.NDArray[np.float64],
        "attitude.observer_estimate": npt.NDArray[np.float64],
        "attitude.eta_hat": npt.NDArray[np.float64],
        "status": Dict[str, Any],
        "metrics": Dict[str, Any],
        "gains": Dict[str, Any],
        "gain_set": str,
    },
)

class ParameterError(ValueError):
    """A parameter failed validation; ``parameter`` names it."""

    parameter: str

class QuadrotorParams:
    def __init__(self, *, mass: float, inertia: _Vec, **rest: Any) -> None: ...
    @staticmethod
    def preset(name: str = "A") -> "QuadrotorParams": ...
    def replace(self, **changes: Any) -> "QuadrotorParams": ...
    def with_uncertainty(self, mass_error: float, inertia_error: Union[float, _Vec]) -> "QuadrotorParams": ...
    def authority(self) -> Dict[str, Any]: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def __getnewargs_ex__(self) -> Tuple[Tuple[()], Dict[str, Any]]: ...
    def __eq__(self, other: object) -> bool: ...
    @property
    def mass(self) -> float: ...
    @property
    def inertia(self) -> Tuple[float, float, float]: ...
    @property
    def arm_length(self) -> float: ...
    @property
    def frame(self) -> str: ...
    @property
    def rotor_inertia(self) -> float: ...
    @property
    def thrust_coefficient(self) -> float: ...
    @property
    def drag_coefficient(self) -> float: ...
    @property
    def angular_drag_quadratic(self) -> Tuple[float, float, float]: ...
    @property
    def angular_drag_linear(self) -> Tuple[float, float, float]: ...
    @property
    def translational_drag(self) -> Tuple[float, float, float]: ...
    @property
    def gravity(self) -> float: ...
    @property
    def motor_time_constant(self) -> float: ...
    @property
    def rotor_speed_min(self) -> float: ...
    @property
    def rotor_speed_max(self) -> float: ...
    @property
    def hover_thrust(self) -> float: ...
    @property
    def hover_rotor_speed(self) -> float: ...

class Plant:
    def __init__(self, params: QuadrotorParams, model: str = "paper") -> None: ...
    def reset(
        self,
        *,
        position: Optional[_Vec] = None,
        attitude: Optional[_Vec] = None,
        velocity: Optional[_Vec] = None,
        attitude_rate: Optional[_Vec] = None,
    ) -> None: ...
    def step(self, thrust: float, torque: _Vec, dt: float, disturbance: Optional[Mapping[str, Any]] = None) -> bool: ...
    @property
    def position(self) -> npt.NDArray[np.float64]: ...
    @property
    def velocity(self) -> npt.NDArray[np.float64]: ...
    @property
    def attitude(self) -> npt.NDArray[np.float64]: ...
    @property
    def attitude_rate(self) -> npt.NDArray[np.float64]: ...
    @property
    def t(self) -> float: ...
    @property
    def model(self) -> str: ...
    @property
    def params(self) -> QuadrotorParams: ...
    @property
    def state(self) -> Dict[str, npt.NDArray[np.float64]]: ...

class ControlOutput:
    @property
    def thrust(self) -> float: ...
    @property
    def torque(self) -> npt.NDArray[np.float64]: ...
    @property
    def attitude_command(self) -> npt.NDArray[np.float64]: ...
    @property
    def virtual_control(self) -> npt.NDArray[np.float64]: ...
    @property
    def diagnostics(self) -> Dict[str, Dict[str, npt.NDArray[np.float64]]]: ...
    def __iter__(self) -> Any: ...

class Controller:
    def __init__(self, name: str = "nn-nftsmc", params: Optional[QuadrotorParams] = None, gains: Optional[_Gains] = None) -> None: ...
    def update(self, t: float, state: Any, reference: Any) -> ControlOutput: ...
    def reset(self) -> None: ...
    def set_saturated(self, saturated: bool) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def gains(self) -> Dict[str, Union[float, List[float]]]: ...
    @property
    def params(self) -> QuadrotorParams: ...

def controllers() -> List[str]: ...
def plants() -> List[str]: ...
def default_gains(name: str) -> Dict[str, Union[float, List[float]]]: ...
def flight_gains(
    name: str, params: QuadrotorParams, rate: float, *, sensing: Any = None
) -> Dict[str, Union[float, List[float]]]: ...

class Sensor:
    def __init__(self, noise: Any = None) -> None: ...
    def measure(self, state: Any, dt: float) -> Dict[str, npt.NDArray[np.float64]]: ...
    def reset(self) -> None: ...
    @property
    def noise(self) -> Dict[str, Any]: ...
    @property
    def is_perfect(self) -> bool: ...

class VecEnv:
    def __init__(
        self,
        scenarios: List[Mapping[str, Any]],
        params: List[Optional[QuadrotorParams]],
        *,
        mode: str,
        plant: str,
        controller: str,
        gains: Optional[_Gains],
        noise: Any,
        dt: float,
        action_repeat: int,
        duration: Optional[float],
        residual_scale: float,
        initial_position_noise: float,
        reward_position_scale: float,
        reward_action_weight: float,
        max_position_error: float,
        max_velocity_error: float,
        max_acceleration: float,
        max_tilt: float,
        max_rate: float,
        seed: int,
        threads: int,
    ) -> None: ...
    def reset(self, seed: Optional[int] = None) -> None: ...
    def step(self, actions: npt.NDArray[Any]) -> None: ...
    @staticmethod
    def termination_reasons() -> List[str]: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def observations(self) -> npt.NDArray[np.float32]: ...
    @property
    def rewards(self) -> npt.NDArray[np.float64]: ...
    @property
    def terminated(self) -> npt.NDArray[np.bool_]: ...
    @property
    def truncated(self) -> npt.NDArray[np.bool_]: ...
    @property
    def final_observations(self) -> npt.NDArray[np.float32]: ...
    @property
    def reasons(self) -> npt.NDArray[np.uint8]: ...
    @property
    def saturated(self) -> npt.NDArray[np.bool_]: ...
    @property
    def position_errors(self) -> npt.NDArray[np.float64]: ...
    @property
    def states(self) -> npt.NDArray[np.float64]: ...
    @property
    def times(self) -> npt.NDArray[np.float64]: ...
    @property
    def observation_high(self) -> List[float]: ...
    @property
    def noise_seeds(self) -> List[int]: ...
    @property
    def episode_steps(self) -> int: ...
    @property
    def gains(self) -> Tuple[Dict[str, Union[float, List[float]]], str]: ...

def noise_presets() -> Tuple[List[str], str]: ...
def noise_model(noise: Any) -> Dict[str, Any]: ...
def flight_controllers() -> List[str]: ...
def run_gains(
    name: str,
    plant: str,
    dt: Optional[float] = None,
    params: Optional[QuadrotorParams] = None,
    gains: Optional[_Gains] = None,
    noise: Any = None,
    *,
    rate: Optional[float] = None,
    gain_set: str = "auto",
) -> Tuple[Dict[str, Union[float, List[float]]], str]: ...
def simulate(
    scenario: Mapping[str, Any],
    controller: str = "nn-nftsmc",
    plant: str = "paper",
    dt: float = 1e-3,
    *,
    params: Optional[QuadrotorParams] = None,
    gains: Optional[_Gains] = None,
    duration: Optional[float] = None,
    envelope: Optional[Mapping[str, float]] = None,
    settling_band: Optional[float] = None,
    setpoint_filter: Optional[Mapping[str, float]] = None,
    noise: Any = None,
    sample_every: int = 1,
    max_memory: Optional[int] = None,
    on_chunk: Optional[Callable[[Dict[str, Any]], Any]] = None,
    chunk_size: int = 65536,
    gain_set: str = "auto",
    rate: Optional[float] = None,
) -> _Record: ...
def simulate_batch(
    scenarios: Sequence[Mapping[str, Any]],
    controllers: Sequence[Tuple[str, Optional[_Gains]]],
    params: Sequence[Optional[QuadrotorParams]],
    plants: Sequence[str],
    jobs: npt.NDArray[np.int64],
    dt: float = 1e-3,
    *,
    duration: Optional[float] = None,
    envelope: Optional[Mapping[str, float]] = None,
    settling_band: Optional[float] = None,
    setpoint_filter: Optional[Mapping[str, float]] = None,
    noise: Any = None,
    keep_trajectories: bool = False,
    sample_every: int = 1,
    threads: int = 0,
    max_memory: Optional[int] = None,
    on_progress: Optional[Callable[[int, int], Any]] = None,
) -> Dict[str, Any]: ...
def montecarlo(
    scenario: Mapping[str, Any],
    controllers: Sequence[Tuple[str, Optional[_Gains]]],
    runs: int,
    seed: int = 0,
    plant: str = "paper",
    dt: float = 1e-3,
    *,
    params: Optional[QuadrotorParams] = None,
    perturbation: Optional[Mapping[str, Any]] = None,
    gain_set: str = "auto",
    duration: Optional[float] = None,
    envelope: Optional[Mapping[str, float]] = None,
    settling_band: Optional[float] = None,
    setpoint_filter: Optional[Mapping[str, float]] = None,
    threshold: Optional[float] = None,
    threads: int = 0,
    max_memory: Optional[int] = None,
    on_progress: Optional[Callable[[int, int], Any]] = None,
) -> Dict[str, Any]: ...
def memory_limit(max_memory: Optional[int] = None) -> int: ...
def paper_scenario(n: int) -> Dict[str, Any]: ...
def reference(scenario: Mapping[str, Any], t: _Vec) -> Dict[str, npt.NDArray[np.float64]]: ...
def disturbance(scenario: Mapping[str, Any], t: _Vec) -> Dict[str, Any]: ...
def check_scenario(scenario: Mapping[str, Any]) -> Dict[str, Any]: ...
