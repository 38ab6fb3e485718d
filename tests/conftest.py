"""Shared test setup: the ``lammps`` marker for tests that run the real LAMMPS, and small helpers.

``pytest -m "not lammps"`` runs the fast suite (no LAMMPS process); ``pytest -m lammps`` only the real runs.
Shared helpers live in modules not named ``test_*`` (``project_cli``, ``synthetic_runs``; the two-body collision
box is ``benchmarks._collisions``).
A test is marked when it is decorated with ``@pytest.mark.lammps`` or when it uses one of the fixtures in
:data:`LAMMPS_FIXTURES` (module fixtures that make and run a real scene).
"""
from __future__ import annotations

import pytest

#: fixtures (in any test module) that run LAMMPS: every test using one of them is a ``lammps`` test
LAMMPS_FIXTURES = {"runs", "run_dir", "prof20", "rest_run", "linear_run", "smoke_run"}


def pytest_collection_modifyitems(config, items):
    for item in items:
        if LAMMPS_FIXTURES & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.lammps)
