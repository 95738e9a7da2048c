import numpy as np
import pytest

from bindings import firmware as fw


@pytest.fixture
def ecu_defaults():
    """The firmware's default ECU parameters, as a nested dict (from the C)."""
    return fw.struct_to_dict(fw.default_params()[0])


def f32(x):
    """float32 rounding of scalars or arrays, as the C sees its inputs."""
    return np.float32(x).astype(np.float64) if np.ndim(x) == 0 else np.asarray(x, np.float32).astype(np.float64)
