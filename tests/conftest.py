"""Shared test set-up: one Taichi runtime per test session (vesselnet.backend.init), and the
two tiers of the suite.

`python -m pytest -q tests` runs the fast tier (about a minute on 2 cores): every feature's
tests but the long ones.  Tests marked `slow` (long physics runs, ensembles and Dask
clusters, kill-and-resume, calibration rounds, the comparison with the circulation
package) run with `--all` (everything, what .ci/run does) or `-m slow` (only them)."""
import os

import pytest

from vesselnet import backend

backend.init("cpu")

SHARED = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "..", "shared")


def pytest_addoption(parser):
    parser.addoption("--all", action="store_true",
                     help="run the slow tests too (the whole suite, as .ci/run does)")


def pytest_collection_modifyitems(config, items):
    """Leave the slow tests out unless --all is given or a -m expression chooses."""
    if config.getoption("--all") or config.option.markexpr:
        return
    slow = [it for it in items if "slow" in it.keywords]
    if slow:
        config.hook.pytest_deselected(items=slow)
        items[:] = [it for it in items if "slow" not in it.keywords]


def pytest_report_header(config):
    if not (config.getoption("--all") or config.option.markexpr):
        return "the fast tier: tests marked slow are left out (--all runs everything)"


@pytest.fixture
def shared_dir():
    """Path of ../shared (reference material), or skip when it is absent."""
    if not os.path.isdir(SHARED):
        pytest.skip("../shared is not present")
    return SHARED
