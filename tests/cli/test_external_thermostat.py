"""A thermostat defined outside kinmix drops into the theory and the simulator, with no edit to kinmix.

A throwaway distribution (written into ``tmp_path`` as ``pip install`` would leave
it: a module and a ``*.dist-info`` with ``entry_points.txt``) provides white noise
without drag: ``dT_i/dt = q`` for every species (``q = Q nu(1)``), no first-order
term of its own, and the compiled step ``V -> V + sqrt(q h / m_i) xi`` at both ends
of each time step (``h = dt/2``).  ``Q`` is a parameter the thermostat declares itself
(``heating``, a ``kinmix.plugin.Parameter``), set with the spec string
``--thermostat 'white-noise(heating=0.1)'`` or in a scene.  The theory must balance it
species by species, ``zeta_i T_i = q``, and ``kinmix simulate`` must run it.
"""

import json

import numpy as np
import pytest

from kinmix import Mixture, registry
from kinmix.errors import ParameterError
from kinmix.theory import zeroth_order
from kinmix.theory.cooling import partial_cooling_rates
from kinmix.theory.units import collision_frequency
from support import invoke
from tests.cli.test_external_plugin import on_path, write_distribution

MODULE = '''
"""White noise without drag: a third-party kinmix thermostat (test fixture)."""
import math

import numpy as np
from numba import cfunc

from kinmix.plugin import Parameter, Thermostat, collision_frequency
from kinmix.plugin.compiled import STATUS_OK, STEP_SIGNATURE, xo_double

#: the heating rate dT_i/dt in units of nu(1) (temperature unit 1), declared like every kinmix parameter
HEATING = Parameter(
    name="heating",
    value_type="real",
    help="heating rate dT_i/dt of the white noise",
    unit="nu(1), eq. (5.1.2) at T = 1",
    low=0.0,
    low_open=True,
    high=10.0,
    default=0.05,
    key="heating",
    table="thermostat",
)


@cfunc(STEP_SIGNATURE, cache=False)
def kick(stage, v, frame, moments, masses, counts, rng, dt, params, energy):
    c = frame[0]
    b = frame[1]
    d = v.shape[1]
    s0, s1, s2, s3 = rng[0], rng[1], rng[2], rng[3]
    hi = 0
    for s in range(counts.shape[0]):
        lo = hi
        hi = lo + counts[s]
        m = masses[s]
        amp = math.sqrt(params[0] * 0.5 * dt / m)
        for p in range(d):
            for q in range(d):
                moments[s, p, q] = 0.0
        for k in range(lo, hi):
            v[k, 0] = c * (v[k, 0] - b * v[k, 1])
            for p in range(1, d):
                v[k, p] = c * v[k, p]
            old = 0.0
            for p in range(d):
                old += v[k, p] * v[k, p]
                u1, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
                u2, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
                v[k, p] += amp * math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(2.0 * math.pi * u2)
            new = 0.0
            for p in range(d):
                new += v[k, p] * v[k, p]
                for q in range(d):
                    moments[s, p, q] += m * v[k, p] * v[k, q]
            energy[3] += 0.5 * m * (new - old)
    frame[0] = 1.0
    frame[1] = 0.0
    rng[0], rng[1], rng[2], rng[3] = s0, s1, s2, s3
    return STATUS_OK


class WhiteNoise(Thermostat):
    name = "white-noise"
    description = "white noise without drag, dT_i/dt = Q nu(1) (test plugin)"
    reference = "none"
    scale_free = False
    theories = ("gdh", "maxwellian")
    parameters = (HEATING,)

    def energy_input(self, mixture, temperatures):
        q = self.value("heating") * collision_frequency(mixture, 1.0)
        gain = np.broadcast_to(q, np.shape(temperatures))
        return gain, np.zeros(np.shape(temperatures))

    def kinetic_shift(self, state):
        return np.zeros((state.mixture.n_species,) + np.shape(state.zeta))

    def simulation_step(self, mixture, protocol):
        return kick, [self.value("heating") * float(collision_frequency(mixture, 1.0))]
'''

ENTRY_POINTS = """
[kinmix.thermostats]
white-noise = noise_thermostat:WhiteNoise
"""

MIXTURE = ["--x1", "0.5", "--mass-ratio", "4", "--diameter-ratio", "2", "--phi", "0.1", "--alpha", "0.8"]


@pytest.fixture
def noise(tmp_path, monkeypatch):
    write_distribution(tmp_path, "noise_thermostat", ENTRY_POINTS, MODULE)
    with on_path(monkeypatch, tmp_path) as root:
        yield root
    import sys

    sys.modules.pop("noise_thermostat", None)


@pytest.mark.parametrize("heating", [None, 0.2])
def test_the_white_noise_thermostat_is_balanced_species_by_species(noise, heating):
    assert "white-noise" in registry.names("thermostat")
    spec = "white-noise" if heating is None else f"white-noise(heating={heating})"
    status, out, err = invoke("theory", *MIXTURE, "--thermostat", spec, "--json")
    assert status == 0, err
    payload = json.loads(out)
    q = 0.05 if heating is None else heating  # the declared default, or the value given
    assert payload["thermostat"] == f"white-noise(heating={q})"
    assert {r["theory"] for r in payload["results"]} == {"gdh", "maxwellian"}
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
    state = zeroth_order(mix, thermostat=spec)
    T = np.asarray(state.temperatures) * state.thermostat_temperature
    np.testing.assert_allclose(
        partial_cooling_rates(mix, state.chi, T) * T, q * collision_frequency(mix, 1.0), rtol=1e-10
    )
    gdh = next(r for r in payload["results"] if r["theory"] == "gdh")
    assert gdh["temperature_ratio"] == pytest.approx(float(state.temperature_ratio), rel=1e-12)
    # the value reaches the zeroth order: the bath temperature of the state follows q
    if heating is not None:
        default = zeroth_order(mix, thermostat="white-noise")
        assert state.thermostat_temperature != pytest.approx(default.thermostat_temperature, rel=1e-6)


@pytest.mark.parametrize(
    "argv, starts",
    [
        (["--thermostat", "white-noise", "--friction", "1"], "friction:"),
        (["--thermostat", "white-noise(friction=1)"], "friction:"),
        (["--thermostat", "white-noise(heating=-1)"], "heating: -1.0 is not allowed; must be in (0, 10]"),
        (["--thermostat", "white-noise(heating=0.1,0.2)"], "heating:"),
        (["--thermostat", "gaussian(heating=1)"], "heating: '1' is not allowed; must be not given: thermostat "),
        (["--thermostat", "bath(heating=1)"], "heating:"),
    ],
)
def test_the_white_noise_thermostat_is_refused_a_parameter_it_has_not(noise, argv, starts):
    status, _, err = invoke("theory", *MIXTURE, *argv)
    assert status == 2 and err.startswith("kinmix: error: " + starts), err
    assert len(err.strip().splitlines()) == 1


def test_a_scene_takes_the_white_noise_thermostat_with_its_own_parameter(noise):
    from kinmix.scenes.scene import loads

    text = """
name = "noise"
thermostat = [{ name = "white-noise", heating = 0.2 }, "white-noise(heating=0.1)", "gaussian"]
[mixture]
x1 = 0.5
mass_ratio = 4
diameter_ratio = 2
phi = 0.1
alpha = 0.8
[theory]
names = ["gdh"]
[plot]
quantity = "eta"
x = "alpha"
"""
    s = loads(text)
    assert s.thermostats == ("white-noise(heating=0.2)", "white-noise(heating=0.1)", "gaussian")
    with pytest.raises(ParameterError) as info:
        loads(text.replace("heating = 0.2", "heating = 20.0"))
    assert info.value.field == "thermostat[0].heating"
    with pytest.raises(ParameterError) as info:
        loads(text.replace("heating = 0.2", "friction = 0.2"))
    assert info.value.field == "thermostat[0].friction"


def test_the_white_noise_thermostat_simulates(noise):
    status, out, err = invoke(
        "simulate", *MIXTURE, "--thermostat", "white-noise(heating=0.1)", "--particles", "600", "--replicas", "2",
        "--shear-rate", "0.05", "--shear-rate", "0.1", "--collisions-per-particle", "60", "--workers", "1",
        "--quiet", "--json",
    )  # fmt: skip
    assert status in (0, 3), err  # 3: ran, but too short to pass every convergence check
    payload = json.loads(out)
    assert payload["thermostat"] == "white-noise(heating=0.1)"
    theory = payload["theory"]["gdh"]
    assert np.isfinite(payload["temperature_ratio"]) and np.isfinite(payload["eta"])
    # the sheared steady state's T1/T2 is the homogeneous theory's to within the run's own error and the
    # shift of order a*^2 that shear makes (a* <= 0.1: below 1 %)
    value, err = payload["temperature_ratio"], payload["temperature_ratio_err"]
    assert abs(value - theory["temperature_ratio"]) <= 4 * err + 0.01 * theory["temperature_ratio"]


def test_a_thermostat_whose_parameter_is_not_a_declaration_is_one_line_naming_it(noise):
    from kinmix.errors import PluginError

    cls = registry.get_class("thermostat", "white-noise")
    broken = type("Broken", (cls,), {"name": "broken-noise", "parameters": ("heating",)})
    with pytest.raises(PluginError) as info:
        broken.declarations()
    assert "'broken-noise'" in str(info.value) and "'heating'" in str(info.value)
    assert "\n" not in str(info.value)
