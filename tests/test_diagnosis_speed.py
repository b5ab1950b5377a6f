"""The second core (:mod:`hiro.parallel`) and the faster least squares of the diagnosis: the same
results as the serial, exact code, not merely close ones."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from test_diagnosis_noise_level import _design  # one copy (tests/ is on sys.path)
from test_diagnosis_physics import draw_seed


@pytest.fixture
def two(monkeypatch):
    from hiro.parallel import WORKERS_ENV

    monkeypatch.setenv(WORKERS_ENV, "2")


def test_split_map_is_the_serial_map_with_half_of_it_in_another_process(two):
    from hiro.parallel import split_map

    parent = os.getpid()
    out = split_map(lambda x: (x * x, os.getpid()), range(7))
    assert [v for v, _ in out] == [x * x for x in range(7)]
    pids = [p for _, p in out]
    assert pids[0::2] == [parent] * 4
    assert len(set(pids[1::2])) == 1 and pids[1] != parent  # the odd items: one child


def test_split_map_serial_when_told(monkeypatch):
    from hiro.parallel import WORKERS_ENV, split_map

    monkeypatch.setenv(WORKERS_ENV, "1")
    assert {p for p in split_map(lambda x: os.getpid(), range(4))} == {os.getpid()}


def test_an_exception_in_the_child_is_raised_in_the_parent(two):
    from hiro.parallel import split_map

    def fn(x):
        if x == 3:
            raise KeyError(f"item {x}")
        return x

    with pytest.raises(KeyError, match="item 3"):
        split_map(fn, range(5))


def test_a_child_that_dies_is_replaced_by_the_serial_loop(two):
    """A child killed before it answers (here it exits at once) loses nothing: its items are
    computed in the parent."""
    from hiro.parallel import split_map

    parent = os.getpid()

    def fn(x):
        if os.getpid() != parent:
            os._exit(3)
        return -x

    assert split_map(fn, range(6)) == [0, -1, -2, -3, -4, -5]


def test_a_long_log_parsed_in_two_halves_is_the_table(two):
    from hiro.logfile import PARALLEL_PARSE_ROWS, _fast_parse

    rng = np.random.default_rng(draw_seed(9301))
    table = rng.normal(size=(PARALLEL_PARSE_ROWS + 17, 5)) * 10.0 ** rng.integers(-3, 4, (1, 5))
    body = [",".join(repr(float(v)) for v in row) for row in table]
    assert np.array_equal(_fast_parse(body, 5), table)
    body[PARALLEL_PARSE_ROWS - 3] = body[PARALLEL_PARSE_ROWS - 3].replace(",", ",x", 1)  # in the second half
    assert _fast_parse(body, 5) is None  # the careful path then names the cell


def test_normal_equations_fit_what_lstsq_fits_on_a_collinear_design():
    """The noise level's design has bins that sum to one (exactly collinear columns): the projection
    through the normal equations (:func:`_normal_solve`) leaves the residual ``lstsq`` leaves."""
    from hiro.analyses.diagnosis.core import _project_out

    rng = np.random.default_rng(draw_seed(9302))
    t = np.arange(3000) * 1e-3
    X = _design(rng, t)
    assert np.linalg.matrix_rank(X) < X.shape[1]
    y = X[:, :6] @ rng.normal(size=6) + rng.normal(0, 0.1, len(t))
    sc = np.sqrt(np.mean(X * X, axis=0))
    A = X[:, sc > 0] / sc[sc > 0]
    reference = y - A @ np.linalg.lstsq(A, y, rcond=None)[0]
    got = _project_out(X, y)
    assert np.max(np.abs(got - reference)) < 1e-7 * np.std(y)
    assert np.std(got) < 0.11  # the fit is there: the signal is gone, the noise is left


def test_a_twin_signature_is_a_correlation_of_one_and_follows_a_new_regressor():
    from hiro.analyses.diagnosis.core import _same_signature
    from hiro.analyses.diagnosis.effects.base import Candidate

    rng = np.random.default_rng(draw_seed(9303))
    x = rng.normal(size=(500, 2, 1))
    a = Candidate("armature", "j", np.array([3, 1]), x, 1)
    b = Candidate("mass_error", "l", np.array([1, 3]), -2.5 * x[:, ::-1, :], 1)  # same columns, other order
    c = Candidate("viscous_friction", "j", np.array([3, 1]), rng.normal(size=(500, 2, 1)), 1)
    assert _same_signature(b, a) and not _same_signature(c, a)
    c.phi = 4.0 * x  # a candidate whose regressor is replaced is compared on the new one
    assert _same_signature(c, a)


def test_a_diagnosis_on_two_cores_is_the_diagnosis_on_one(monkeypatch):
    """The whole diagnosis of an adversarial log (noise levels per joint and the forward replays on
    the second core): the same report, number for number, as with one process."""
    from hiro.analyses.diagnosis.adversarial import draw_adversarial
    from hiro.analyses.diagnosis.core import diagnose
    from hiro.parallel import WORKERS_ENV

    seed = draw_seed(820094)  # a dead band on a finger: causes and a probe, some selection to do
    print("seed", seed)
    case = draw_adversarial(seed, duration=6.0)
    reports = []
    for n in ("1", "2"):
        monkeypatch.setenv(WORKERS_ENV, n)
        d = diagnose(case.log, keep_series=False)
        js = d.to_json()
        js["info"].pop("seconds")
        reports.append(json.dumps(js, sort_keys=True))  # (NaN equal to NaN)
    assert reports[0] == reports[1]
