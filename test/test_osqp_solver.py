"""`PeriodicQP` and a Ctrl-C that lands inside one of its solves."""

import os
import signal
import subprocess

from baxter_constrained_ctrl.controllers.osqp_solver import PeriodicQP
import numpy as np
import pytest
import scipy.sparse as sp

N = 1000


@pytest.fixture
def sigint_seen():
    """Replace the SIGINT handler with one that counts; restore it afterwards."""
    seen = []
    previous = signal.signal(signal.SIGINT, lambda number, frame: seen.append(number))
    yield seen
    signal.signal(signal.SIGINT, previous)


def test_a_sigint_that_lands_inside_a_solve_reaches_the_process_handler(sigint_seen):
    # a QP whose 60000 iterations take OSQP about 10 s here; the signal comes at 0.5 s
    rng = np.random.default_rng(1)
    M = sp.random(N, N, density=0.002, random_state=rng, format='csc')
    P = sp.triu(M.T @ M + sp.identity(N) * 1e-3, format='csc')
    A = (sp.random(N, N, density=0.002, random_state=rng) + sp.identity(N)).tocsc()
    bound = np.ones(N)
    qp = PeriodicQP(P, rng.normal(size=N), A, -bound, bound, verbose=False, eps_abs=1e-14,
                    eps_rel=1e-14, max_iter=60000, polishing=False, adaptive_rho=False)
    # another process sends it: the solve holds the GIL, so no thread of ours could
    sender = subprocess.Popen(['sh', '-c', f'sleep 0.5; kill -INT {os.getpid()}'])
    solution = qp.solve(rng.normal(size=N), -bound, bound, A.data)
    sender.wait(timeout=10)
    assert solution.status == 'interrupted'      # OSQP caught it (its handler, in the solve)
    assert not solution.solved
    assert sigint_seen == [signal.SIGINT]        # and passed it on: the node still stops
