"""What ``ibis-pin flight`` does not import (issue 15: its start-up time): scipy.integrate,
scipy.optimize and scipy.spatial (~0.13 s together), and the replay's quaternions that replace
scipy.spatial's Rotation are scipy's bit for bit."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
from scipy.spatial.transform import Rotation

from ibis_pin.outputs.replay.commands import matrix_of_quaternion, quaternion_of_matrix

NOT_IMPORTED = ("scipy.integrate", "scipy.optimize", "scipy.spatial")

_PROBE = f"""
import sys, tempfile
import ibis_pin.jobs.flight
print(sorted(m for m in {NOT_IMPORTED!r} if m in sys.modules))
from ibis_pin.cli import main
with tempfile.TemporaryDirectory() as tmp:
    main(["flight", "--speed", "15", "--gait", "table51", "--no-trim", "--cycles", "1", "--out", tmp + "/o"])
print(sorted(m for m in {NOT_IMPORTED!r} if m in sys.modules))
"""


def test_flight_job_imports_neither_integrate_nor_optimize_nor_spatial():
    # property: after importing the job module, and after a table51 flight with its static
    # optimisation, figures and replay, none of the three is in sys.modules
    run = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, env=os.environ.copy(),
                         timeout=300)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert lines[0] == "[]" and lines[-1] == "[]", run.stdout


def test_quaternion_of_matrix_is_scipys():
    # property: Rotation.from_matrix(R).as_quat() bit for bit, over random rotations and the four
    # branches (largest of R00, R11, R22, trace) at the half turns about x, y, z and the identity
    rotations = np.concatenate([Rotation.random(2000, random_state=15).as_matrix(),
                                np.diag([1.0, -1.0, -1.0])[None], np.diag([-1.0, 1.0, -1.0])[None],
                                np.diag([-1.0, -1.0, 1.0])[None], np.eye(3)[None]])
    quat = quaternion_of_matrix(rotations)
    assert np.array_equal(quat, Rotation.from_matrix(rotations).as_quat())
    assert set(np.argmax(np.abs(quat), axis=1)) == {0, 1, 2, 3}


def test_matrix_of_quaternion_is_scipys():
    # property: Rotation.from_quat(q).as_matrix() bit for bit, for non-unit quaternions (normalised
    # first), a stack and a single one
    quat = np.random.default_rng(15).normal(size=(2000, 4))
    assert np.array_equal(matrix_of_quaternion(quat), Rotation.from_quat(quat).as_matrix())
    assert np.array_equal(matrix_of_quaternion(quat[0]), Rotation.from_quat(quat[0]).as_matrix())
