"""brsbench.generator: the nonlinear bearing-rotor model with a ball defect (docs/model.md).

``simulate`` runs one case, ``simulate_batch`` many in parallel; ``characteristic_frequencies``
gives a bearing's defect frequencies; ``get_bearing`` reads a bearing from ``conf/bearing/``.
"""

if __name__ != "brsbench.generator":
    raise ImportError(
        f"this folder is the package 'brsbench.generator', imported here as {__name__!r}; "
        "install the project (pip install -e .) and write 'import brsbench.generator'")

from .geometry import (  # noqa: E402
    Bearing,
    ball_stiffness,
    bearing_names,
    characteristic_frequencies,
    defect_depth_m,
    get_bearing,
    hertz_coefficient,
)
from .measurement import sensor_response  # noqa: E402
from .simulate import (  # noqa: E402
    Simulation,
    SimulationError,
    add_noise,
    parse_channels,
    resolve_config,
    simulate,
    simulate_batch,
    unit_noise,
)

__all__ = [
    "Bearing",
    "Simulation",
    "SimulationError",
    "add_noise",
    "ball_stiffness",
    "bearing_names",
    "characteristic_frequencies",
    "defect_depth_m",
    "get_bearing",
    "hertz_coefficient",
    "parse_channels",
    "resolve_config",
    "sensor_response",
    "simulate",
    "simulate_batch",
    "unit_noise",
]
