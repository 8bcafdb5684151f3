"""Torques computed from many threads at once equal the serial ones, bit for bit.

Every public route to motor torques is covered: ``dynamics.torques`` with ``method="pinocchio"``
and both solvers (structured and generic, with and without an external platform force), Method A
(``lagrange``) and Method B (``virtual_work``). The models come from the shared cache
(:func:`delta_pin.dynamics.delta_model`), so threads asking for the same robot get the same
:class:`~delta_pin.pinocchio_model.DeltaModel`; its Pinocchio ``Data`` must be each thread's own.

| check | tolerance | reason |
|---|---|---|
| threaded vs serial torques | bit for bit | same arithmetic, same inputs: only a raced ``Data`` changes a digit |
| one shared ``Data`` | some sample differs | the check above can fail: jobs sharing one ``Data`` go wrong |
"""

from __future__ import annotations

import itertools
import random
import sys
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pinocchio as pin
from helpers import THESIS

from delta_pin.dynamics import delta_model, torques
from delta_pin.dynamics.closed_loop import inverse_dynamics
from delta_pin.straight_line import builtin_trajectory

PARAMS = THESIS.replace(payload=0.3, m_elbow=0.05, I_motor=0.004)
DT = 4e-3  # s: a few hundred samples per trajectory keeps the generic solver's share of the run short
F_EXT = np.array([4.0, -3.0, 12.0])  # N on the platform: the generic solver's per-sample rnea(…, fext) path

# (method, mass model, solver, external force): every route to torques; Methods A and B are lumped only.
ROUTES = [
    ("pinocchio", "lumped", "structured", None),
    ("pinocchio", "distributed", "structured", F_EXT),
    ("pinocchio", "adams", "generic", None),
    ("pinocchio", "distributed", "generic", F_EXT),
    ("pinocchio", "lumped", "generic", None),
    ("lagrange", "lumped", "structured", F_EXT),
    ("virtual_work", "lumped", "structured", None),
    ("pinocchio", "adams", "structured", None),
]
MOTIONS = {n: builtin_trajectory(n, PARAMS, dt=DT).joints for n in range(1, 9)}
# Eight jobs, each its own trajectory and route (so mass models and solvers mix), run three times over.
JOBS = [(n, *route) for n, route in zip(MOTIONS, ROUTES, strict=True)]


def run(job) -> np.ndarray:
    n, method, mass_model, solver, f_ext = job
    return torques(PARAMS, MOTIONS[n], method, mass_model, f_ext, solver)


def test_torques_from_eight_threads_at_once_equal_the_serial_result():
    serial = {job[:2]: run(job) for job in JOBS}
    assert all(np.abs(tau).max() > 1.0 for tau in serial.values())  # real loads, not zeros on both sides
    repeated = JOBS * 3
    random.Random(5).shuffle(repeated)  # neighbours in the queue differ in route and robot
    with ThreadPoolExecutor(max_workers=8) as pool:
        threaded = list(pool.map(run, repeated))
    for job, tau in zip(repeated, threaded, strict=True):
        assert np.array_equal(tau, serial[job[:2]]), job


def test_each_thread_has_its_own_pinocchio_data():
    """The cache hands the same model to every thread, each with its own ``Data``, made once per thread."""
    model = delta_model(PARAMS, "adams")
    main = model.data, model.constraint_datas
    meet = threading.Barrier(4)  # four distinct threads, each holding its objects while the others look

    def look(_):
        meet.wait(timeout=30)
        return delta_model(PARAMS, "adams"), model.data, model.data, model.constraint_datas

    with ThreadPoolExecutor(max_workers=4) as pool:
        seen = list(pool.map(look, range(4)))
    assert all(m is model for m, *_ in seen)
    assert all(first is again for _, first, again, _ in seen)  # made once, then kept, within a thread
    datas = [main[0]] + [first for _, first, _, _ in seen]
    cds = [main[1]] + [c for *_, c in seen]
    assert len({id(d) for d in datas}) == len({id(c) for c in cds}) == 5  # alive together, so ids are unique
    assert model.data is main[0]  # the main thread still has its own


def test_a_shared_data_object_would_be_raced():
    """The generic solver writes ``Data`` between its Pinocchio calls; sharing one across threads corrupts it.

    This is the hazard the per-thread ``Data`` removes, shown on purpose so that the bit-for-bit test
    above is known to be able to fail: the same jobs on one ``Data`` give torques that differ.
    """
    model = delta_model(PARAMS, "distributed")
    shared_data = model.model.createData()
    shared_cds = pin.StdVec_RigidConstraintData()
    for cm in model.constraint_models:
        shared_cds.append(cm.createData())

    def generic(motion):
        q, v, a = model.to_generalized(motion)
        return inverse_dynamics(model.model, shared_data, model.constraint_models, shared_cds, model.actuated_v,
                                q, v, a).tau

    motions = [MOTIONS[n] for n in (1, 2, 5, 8)]
    serial = [generic(m) for m in motions]
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-5)  # s: switch threads often, so that a switch inside another's loop is certain
    try:
        for _ in range(5):
            with ThreadPoolExecutor(max_workers=4) as pool:
                threaded = list(pool.map(generic, list(itertools.chain.from_iterable([motions] * 2))))
            if any(not np.array_equal(tau, serial[k % 4]) for k, tau in enumerate(threaded)):
                return
    finally:
        sys.setswitchinterval(interval)
    raise AssertionError("threads sharing one Data never disagreed with the serial result")
