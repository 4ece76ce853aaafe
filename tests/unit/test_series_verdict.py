"""The verdict of a bare series (``lyapunov --series``): tori are never chaotic.

Tori: x(t) = g(sin(2 pi t) + 0.7 sin(2 pi r t + 1)), sampled every 0.05, 10000 samples
(500 periods of the first frequency), for three incommensurate ratios r, three
nonlinearities g (tanh saturation, squaring, clipping) and white measurement noise of
0, 1 and 5 % of the signal's standard deviation: 27 series, true exponent 0.  Chaotic
references, integrated with scipy's DOP853 at rtol = atol = 1e-10 (or iterated): Lorenz x,
Roessler x, the Ueda oscillator x'' + 0.05 x' + x^3 = 7.5 cos t, the Henon map and the
logistic map at r = 4, with the embeddings of test_lyapunov_reference.py.  Periodic: a sine,
a van der Pol limit cycle through tanh, the period-2 logistic map.  Measured shares
(docs/analysis.md, "The verdict from a series"): tori 27 of 27 "not chaotic", 0 chaotic;
chaotic references 5 of 5 chaotic; periodic 3 of 3 "not chaotic".  Asserted: no torus
chaotic, >= 90 % of the tori "not chaotic", >= 80 % of the chaotic references chaotic, every
periodic signal "not chaotic".
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sim_core.analysis.lyapunov import SeriesError
from sim_core.analysis.series_verdict import series_verdict
from sim_core.analysis.spectrum import spectrum
from sim_core.analysis.verdict import assess_motion

RATIOS = {"golden": (1 + 5 ** 0.5) / 2, "sqrt2": 2 ** 0.5, "e/pi": math.e / math.pi}
NONLINEAR = {"tanh": lambda u: np.tanh(1.5 * u), "square": lambda u: u * u, "clip": lambda u: np.clip(u, -0.8, 0.8)}
NOISE = (0.0, 0.01, 0.05)
TORI = [(r, g, nz) for r in RATIOS for g in NONLINEAR for nz in NOISE]


def torus(ratio, g, noise, n=10000, dt=0.05):
    t = np.arange(n) * dt
    x = NONLINEAR[g](np.sin(2 * np.pi * t) + 0.7 * np.sin(2 * np.pi * RATIOS[ratio] * t + 1.0))
    if noise:
        x = x + noise * x.std() * np.random.default_rng(7).standard_normal(n)
    return x, dt


def _flow(f, u0, dt, n, transient):
    t_eval = transient + np.arange(n) * dt
    s = solve_ivp(f, (0.0, t_eval[-1]), u0, method="DOP853", rtol=1e-10, atol=1e-10, t_eval=t_eval)
    assert s.success
    return s.y[0], dt


def _iterate(step, x0, n, transient=500):
    x, out = x0, np.empty(n)
    for i in range(n + transient):
        x = step(x)
        if i >= transient:
            out[i - transient] = x[0]
    return out, 1.0


CHAOTIC = {  # name: (series, dt; embedding as in test_lyapunov_reference.py)
    "lorenz": (lambda: _flow(lambda t, u: [10 * (u[1] - u[0]), u[0] * (28 - u[2]) - u[1], u[0] * u[1] - 8 / 3 * u[2]],
                             [1.0, 1.0, 1.0], 0.02, 10000, 50.0), {"delay": 5}),
    "roessler": (lambda: _flow(lambda t, u: [-u[1] - u[2], u[0] + 0.2 * u[1], 0.2 + u[2] * (u[0] - 5.7)],
                               [1.0, 1.0, 0.0], 0.2, 10000, 300.0), {}),
    "ueda": (lambda: _flow(lambda t, u: [u[1], -0.05 * u[1] - u[0] ** 3 + 7.5 * math.cos(t)], [1.0, 0.0],
                           2 * math.pi / 32, 10000, 200 * math.pi), {}),
    "henon": (lambda: _iterate(lambda s: (1 - 1.4 * s[0] ** 2 + s[1], 0.3 * s[0]), (0.1, 0.0), 5000),
              {"dimension": 2, "delay": 1}),
    "logistic": (lambda: _iterate(lambda s: (4 * s[0] * (1 - s[0]),), (0.3,), 5000), {"dimension": 1, "delay": 1}),
}

PERIODIC = {
    "sine": lambda: (np.sin(2 * np.pi * np.arange(10000) * 0.05 / 1.03), 0.05),
    "van der Pol through tanh": lambda: (np.tanh(_flow(lambda t, u: [u[1], 2 * (1 - u[0] ** 2) * u[1] - u[0]],
                                                       [2.0, 0.0], 0.1, 10000, 100.0)[0]), 0.1),
    "logistic r = 3.2": lambda: _iterate(lambda s: (3.2 * s[0] * (1 - s[0]),), (0.3,), 5000),
}

_SEEN: dict[str, object] = {}


def _verdict(key, make, **kw):
    if key not in _SEEN:
        x, dt = make()
        _SEEN[key] = series_verdict(x, dt, **kw)
    return _SEEN[key]


@pytest.mark.parametrize("ratio,g,noise", TORI, ids=[f"{r}-{g}-{nz:g}" for r, g, nz in TORI])
def test_a_torus_is_never_chaotic(ratio, g, noise):
    v = _verdict(("torus", ratio, g, noise), lambda: torus(ratio, g, noise))
    assert v.verdict != "chaotic", v.reason
    # the spectrum is lines: the variance outside them is the noise's (noise^2), not more
    assert v.broadband < max(2 * noise ** 2, 1e-4) + 1e-3, v.broadband


def test_tori_are_called_not_chaotic():
    verdicts = [_verdict(("torus", *c), lambda c=c: torus(*c)) for c in TORI]
    calls = [v.verdict for v in verdicts]
    assert calls.count("chaotic") == 0
    # measured 27 of 27; "unknown" for a torus is honest but rare
    assert calls.count("not chaotic") >= 0.9 * len(TORI), [(c, v.reason) for c, v in zip(TORI, verdicts)]


def test_chaotic_references_are_called_chaotic():
    verdicts = {name: _verdict(("chaotic", name), make, **kw) for name, (make, kw) in CHAOTIC.items()}
    chaotic = [name for name, v in verdicts.items() if v.verdict == "chaotic"]
    # measured 5 of 5; asserted: at least 80 % (4 of 5)
    assert len(chaotic) >= 0.8 * len(CHAOTIC), {n: v.reason for n, v in verdicts.items()}
    for name in chaotic:
        v = verdicts[name]
        assert v.mle is not None and v.mle.agree and v.mle.exponential and v.motion.zero_one_k >= 0.5
        assert v.broadband >= 0.03
    assert not any(v.verdict == "not chaotic" for v in verdicts.values())


@pytest.mark.parametrize("name", list(PERIODIC))
def test_periodic_signals_are_not_chaotic(name):
    v = _verdict(("periodic", name), PERIODIC[name])
    assert v.verdict == "not chaotic", v.reason
    assert v.motion.motion == "periodic" and v.motion.label.startswith("period-"), v.reason
    if name == "logistic r = 3.2":
        assert v.motion.period == 2


def test_the_json_holds_the_evidence():
    d = _verdict(("chaotic", "roessler"), *CHAOTIC["roessler"][:1], **CHAOTIC["roessler"][1]).as_dict()
    assert d["verdict"] == "chaotic" and "0-1 test" in d["reason"]
    e = d["estimators"]
    assert e["agree"] and e["ci_per_time"][0] < e["lyapunov_per_time"] < e["ci_per_time"][1]
    assert e["rosenstein_per_time"] > 0 and e["kantz_per_time"] > 0


def test_broadband_share():
    t = np.arange(8192) * 0.01
    assert spectrum(np.sin(2 * np.pi * 3.3 * t) + 0.3 * np.sin(2 * np.pi * 7.1 * t), 0.01).broadband_share() < 1e-6
    noise = np.random.default_rng(3).standard_normal(8192)
    assert spectrum(noise, 0.01).broadband_share() > 0.95
    with pytest.raises(ValueError, match="contrast = 0.5 is invalid: allowed"):
        spectrum(noise, 0.01).broadband_share(contrast=0.5)
    with pytest.raises(ValueError, match="half_width = 0 is invalid: allowed"):
        spectrum(noise, 0.01).broadband_share(half_width=0)


def test_a_given_zero_one_k_is_used_and_checked():
    rng = np.random.default_rng(5)
    pts = rng.standard_normal((200, 2))
    assert assess_motion(pts).zero_one_k > 0.5
    assert assess_motion(pts, zero_one=0.1).zero_one_k == 0.1
    with pytest.raises(ValueError, match="zero_one = 2.0 is invalid: allowed"):
        assess_motion(pts, zero_one=2.0)


@pytest.mark.parametrize("x,kw,match", [
    (np.sin(np.arange(300.0)), {}, "allowed >= 400 samples"),
    (np.sin(np.arange(2000.0)), {"dt": 0.0}, "dt = 0.0 is invalid: allowed"),
    (np.sin(np.arange(2000.0)), {"dt": float("nan")}, "dt = nan is invalid: allowed"),
    (np.sin(np.arange(2000.0)), {"chaos_threshold": -1.0}, "chaos_threshold = -1.0 is invalid: allowed"),
    (np.sin(np.arange(2000.0)), {"line_max": 0.5, "broadband_min": 0.1}, "broadband_min = 0.1 is invalid: allowed"),
    (np.ones(2000), {}, "constant"),
])
def test_bad_input_names_the_parameter(x, kw, match):
    with pytest.raises(SeriesError, match=match):
        series_verdict(x, **kw)
