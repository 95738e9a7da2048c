"""ISO 2631-1 Wk weighting: analog check values, digital filter accuracy at 1 kHz."""
import numpy as np
import pytest

from sim import iso2631

FS = 1000.0


@pytest.mark.parametrize("f, want", [(0.5, 0.418), (1.0, 0.4825), (6.31, 1.054), (80.0, 0.132)])
def test_analog_magnitude_check_values(f, want):
    assert iso2631.magnitude(f) == pytest.approx(want, rel=0.01)


def test_shape_band_limits_and_step():
    f = np.array([0.01, 0.4, 4.0, 8.0, 1000.0])
    m = iso2631.magnitude(f)
    assert m[0] < 1e-3 and m[-1] < 1e-2          # band-limited at both ends
    assert m[2] == pytest.approx(1.0, abs=0.05)   # flat ~1 over 4-8 Hz
    assert m[3] == pytest.approx(1.0, abs=0.05)


def test_digital_response_error_at_1khz():
    f = np.geomspace(0.5, 20.0, 40)
    assert np.max(np.abs(iso2631.digital_error(f, FS))) < 1e-3
    assert abs(iso2631.digital_error(80.0, FS)[0]) < 0.02


# Tolerance: the digital filter's own error (< 0.1% to 20 Hz, -0.36% at 40 Hz)
# plus the RMS estimate's.
@pytest.mark.parametrize("f, rel", [(0.8, 1e-4), (2.0, 1e-4), (5.0, 1e-4), (12.5, 1e-4), (40.0, 5e-3)])
def test_time_domain_gain_on_a_sine(f, rel):
    t = np.arange(int(20 * FS)) / FS
    x = np.sin(2 * np.pi * f * t)
    y = iso2631.weight(x, FS)
    keep = t >= 10.0  # after the 0.4 Hz high pass has settled; whole cycles below
    n = int(round(np.floor((t[keep][-1] - 10.0) * f) / f * FS))
    gain = np.sqrt(np.mean(y[keep][:n] ** 2) / np.mean(x[keep][:n] ** 2))
    assert gain == pytest.approx(iso2631.magnitude(f), rel=rel)


def test_bad_sampling_rate_is_refused():
    with pytest.raises(ValueError, match="sampling rate"):
        iso2631.weight(np.zeros(10), 150.0)
