"""A fuzz test of the command line's promise, over every subcommand in ``delta_pin.commands.parser.SUBCOMMANDS``.

Hypothesis builds argument vectors from each subcommand's own parser (so a subcommand added later is
covered without a change here): every option it declares, with valid and hostile values — numbers
from 1e-300 to 1e300, NaN, ±inf, zero and negative counts, malformed text, paths that are missing,
directories, FIFOs, malformed TOML, unwritable or of the wrong extension, tables with a byte-order mark
and CRLF, a column named twice or a value of 1e300, a TOML file with a byte-order mark, and symbolic and
hard links and other spellings of the fixtures — on top of a random subset of options, and for the known
subcommands also mutations of a valid invocation and, for those that read tables or parameter files, an
input and an output drawn from the same fixtures (often one file under two names). Each vector runs
in-process in a scratch directory, and the contract is asserted:

* the exit code is 0 or 2 (``--help``/``--version`` exit 0 too), or 1 for a valid run whose documented answer is
  no, its last stderr line saying so (:data:`ANSWER_IS_NO`: ``design`` without a feasible trial);
* on 2, exactly one line on stderr, starting ``delta-pin``; no file created, changed or removed;
* never a traceback (an exception escaping ``main`` fails the test), never the numerical-failure
  safety net of :mod:`delta_pin.cli` (a NumPy error reached it: a bug to fix at its source);
* on 0, no temporary file left behind and the fixtures untouched, except one named as the output (or the target
  of a symbolic link named so) that is not also named, by any of its names, as an input;
* never longer than the time budget (:data:`TIME_BUDGET_S` per run, enforced by SIGALRM);
* a SIGINT or SIGTERM sent at a drawn instant of the run (one run in five, with the signal handling of the
  command line's entry, :mod:`delta_pin.interrupts`) ends it with 130 or 143 and the one line
  ``delta-pin: interrupted``/``terminated`` last on stderr, no temporary file and no fixture changed — or
  the run ended before the signal, and its exit code is checked as above.

Parallelism options are drawn far above the machine's CPU count too (``--workers 1000``), and
:func:`test_an_output_that_is_one_of_the_inputs_is_refused` draws each spelling of an input as the output.

So that a valid run stays short, every run gets a resource budget of at most 25 000 samples and 0.5 GB
(``--max-samples``/``--max-memory-gb``, for the subcommands that take them; hostile values of those
two are drawn too), and ``view`` always writes ``--html`` (the live viewer plays until Ctrl-C by
design). ``validate``'s and ``design``'s smallest runs need more than 25 000 samples, so they are
fuzzed up to their refusal; ``line``'s valid run reads a fixture line file (``line.toml``: 30 products, the
coarsest duration table that plans) and sweeps two arrival rates, within the budget;
:func:`test_the_line_fuzz_draws_every_line_option` checks that its vectors reach every option of ``line``.

Examples per subcommand: 25 in CI; run it long with ``DELTA_PIN_FUZZ_EXAMPLES``, e.g.
``DELTA_PIN_FUZZ_EXAMPLES=1000 python -m pytest tests/commands/test_cli_fuzz.py`` (1000 examples for
each subcommand), and ``DELTA_PIN_FUZZ_TIME_BUDGET_S`` changes the time budget.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import signal
import tempfile
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from delta_pin import DeltaParams, interrupts
from delta_pin.cli import main
from delta_pin.commands.parser import SUBCOMMANDS, build_parser

pytestmark = pytest.mark.fuzz

EXAMPLES = int(os.environ.get("DELTA_PIN_FUZZ_EXAMPLES", "25"))
TIME_BUDGET_S = float(os.environ.get("DELTA_PIN_FUZZ_TIME_BUDGET_S", "30"))
MAX_SAMPLES = 25_000  # a valid run within it takes a few seconds at most (line's sweep estimates 22 800)
AS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


PARSERS = subcommands()
assert len(PARSERS) == len(SUBCOMMANDS)


# ---------------------------------------------------------------------------- values
FLOATS_HOSTILE = ["nan", "NaN", "inf", "-inf", "1e300", "-1e300", "1e-300", "-1e-300", "1e400", "0", "-0", "-1",
                  "abc", "", "1,5", "0x10", "1e", "--", "5e-324"]
NUMBER = st.one_of(
    st.sampled_from(FLOATS_HOSTILE),
    st.floats(-1e300, 1e300, allow_nan=False).map(repr),
    st.floats(-2.0, 2.0, allow_nan=False).map(lambda v: f"{v:.4g}"),
    st.floats(1e-6, 1e3).map(lambda v: f"{v:.3g}"),
    st.integers(-10, 1000).map(str),
)
COUNT = st.one_of(st.sampled_from(["-1", "0", "1", "2", "3", "8", "9", "19", "20", "5000000", "1" * 30, "1.5", "abc",
                                   "", "1e3"]),
                  st.integers(-5, 200).map(str))
TEXT = st.text(st.characters(codec="utf-8", exclude_characters="\x00"), max_size=12)

FIXTURES = {  # name → content (None: a directory, "FIFO": a named pipe); no output kind accepts these names
    "robot.toml": "L1 = 0.6\ntheta1_step_deg = 30\n",
    "motor.toml": "peak_torque = 8\ncontinuous_torque = 3\nno_load_speed_rpm = 4000\nmotor_constant = 0.4\n"
                  "gear_ratio = 30\n",
    "bad.toml": "L1 = [\n",
    "huge.toml": "L1 = 1e300\n",
    "binary.toml": "\udcff",
    "notes.txt": "hello\n",
    "DIR": None,
    "fifo": "FIFO",
}


def _identification_data() -> str:
    """A small identification file (thesis trajectory 1 every 10 ms and its torques) for ``identify``."""
    import numpy as np

    from delta_pin.dynamics import torques
    from delta_pin.straight_line import builtin_trajectory

    traj = builtin_trajectory(1, dt=0.01)
    table = np.column_stack([traj.t, traj.p, traj.v, traj.a, torques(traj.params, traj.joints)])
    return "t,x,y,z,vx,vy,vz,ax,ay,az,tau1,tau2,tau3\n" + "".join(
        ",".join(repr(float(v)) for v in row) + "\n" for row in table)


FIXTURES["data.csv"] = _identification_data()  # identify's DATA
FIXTURES.update({  # data files as a spreadsheet saves them, and broken ones (issue 26, item 5)
    "points.csv": "x,y,z\n0.1,0,-0.6\n-0.1,0.05,-0.55\n",
    "angles.csv": "theta1,theta2,theta3\n0.1,0.2,0.3\n0.3,0.2,0.1\n",
    "excel.csv": "\ufeffx,y,z\r\n0.1,0,-0.6\r\n\r\n-0.1,0.05,-0.55\r\n",
    "twice.csv": "x,y,z,x\n0.1,0,-0.6,1\n",
    "huge.csv": "theta1,theta2,theta3,x,y,z\n1e300,0.2,0.3,0,0,-0.6\n",
    "bom.toml": "\ufeffL1 = 0.6\r\ntheta1_step_deg = 30\r\n",
})
# line's LINE.toml: the example line with 30 products and the coarsest duration table that plans (2 × 2 plans of
# 40 points; 30 points do not settle), so that a sweep's tables and runs fit the fuzz's 25 000 samples
FIXTURES["line.toml"] = ("[stream]\ncount = 30\nrate_per_min = 400.0\n"
                         "[simulation]\nlateral_points = 2\nbelt_points = 2\nplanner_points = 40\n")
LINKS = {"link.csv": ("points.csv", False), "hard.csv": ("points.csv", True), "link.toml": ("robot.toml", False),
         "hard.toml": ("robot.toml", True)}
"""Links among the fixtures, name → (the fixture, a hard link): an output through one of them is an input by
another name (issue 26, item 4)."""
SPELLINGS = ["./points.csv", "DIR/../robot.toml", "./data.csv"]
"""Other spellings of fixtures."""
OUTPUT_NAMES = ["out.csv", "out.png", "out.svg", "out.pdf", "out.npz", "out.html", "out.xml", "out.urdf",
                "out.mjcf", "out.json", "out.mcap", "out.db3", "out.toml", "bag",
                "p.xyz", "noext", "DIR", "DIR/", "DIR/inner.csv", "DIR/inner.png",
                "missing/x.csv", "notes.txt/x.png", "fifo", "/nonexistent/x.png", "robot.toml", ".", ""]
PATH = st.one_of(st.sampled_from([*FIXTURES, *LINKS, *SPELLINGS, *OUTPUT_NAMES,
                                  *(["/sys/x.csv", "/sys/out.png"] if AS_ROOT else [])]),
                 st.text(st.sampled_from("abcxyz019._-"), min_size=1, max_size=10).filter(lambda s: ".." not in s))

FIELDS = [*DeltaParams.field_names(), "theta1_step_deg", "theta1_min_deg", "motor_azimuths_deg", "colour"]
ASSIGNMENT = st.one_of(
    st.builds(lambda name, value: f"{name}={value}", st.sampled_from(FIELDS), NUMBER),
    st.builds(lambda a, b, c: f"motor_azimuths_deg={a},{b},{c}", NUMBER, NUMBER, NUMBER),
    st.sampled_from(["L1", "=1", "L1==1", "L1=", "=", ""]),
    TEXT,
)
CPUS = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
SEMANTIC = {  # options whose text has a grammar of its own: valid and broken forms of it
    "workers": st.sampled_from(["1", "2", str(CPUS), str(CPUS + 1), str(2 * CPUS), "64", "1000", "1024", "1025",
                                "0", "-1", "1e3", ""]),
    "assignments": ASSIGNMENT,
    "objective": st.sampled_from(["time", "energy", "kappa=0.5", "kappa=1", "kappa=0", "kappa=2", "kappa=nan",
                                  "kappa=", "kappa", "slow", ""]),
    "methods": st.sampled_from(["pinocchio", "lagrange", "virtual_work", "pinocchio,lagrange", "euler", ",", "",
                                "lagrange,lagrange"]),
    "trajectories": st.sampled_from(["1", "8", "1-8", "1,5", "0", "9", "-1", "1-1000000000000", "5-1", "a-b", ",",
                                     "", "1-", "-"]),
    "sweep": st.sampled_from(["arrival=200:400:2", "arrival=300:300:1", "arrival=100:500:3", "robots=1:3",
                              "robots=2:2", "arrival=0:0:2", "arrival=1e5:1e5:1", "arrival=0:1e300:2",
                              "arrival=nan:1:2", "arrival=1:inf:2", "arrival=400:100:3", "arrival=1:2:0",
                              "arrival=1:2:1e9", "arrival=1:2:1001", "arrival=1:2", "arrival=1:2:3:4",
                              "robots=0:3", "robots=3:1", "robots=1:4", "robots=a:b", "robots=1", "speed=1:2:3",
                              "arrival", "=", ""]),
    "max_samples": st.one_of(st.sampled_from(["0", "-1", "1e3", "nan", "abc", ""]),
                             st.integers(1, MAX_SAMPLES).map(str)),
    "max_memory_gb": st.one_of(st.sampled_from(["0", "-1", "nan", "inf", "-inf", "abc", ""]),
                               st.floats(1e-3, 0.5).map(lambda v: f"{v:.3g}")),
}


GENTLE = {  # plausible values of the known options: mutations of a valid run that often stay valid
    "float": st.one_of(st.floats(1e-3, 2.0).map(lambda v: f"{v:.3g}"), st.sampled_from(["0.5", "1", "2", "10", "30"])),
    "int": st.integers(1, 60).map(str),
    "path": st.sampled_from(["out.csv", "out.png", "out.svg", "out.npz", "out.html", "out.xml", "out.urdf",
                             "out.mcap", "out.db3", "out.toml", "robot.toml", "motor.toml", "DIR/inner.png", "val"]),
}


def value_strategy(action: argparse.Action, gentle: bool = False) -> st.SearchStrategy[str]:
    if gentle and action.dest not in ("assignments", "max_samples", "max_memory_gb"):
        if action.choices:
            return st.sampled_from([str(c) for c in action.choices])
        kind = {float: "float", int: "int", Path: "path"}.get(action.type)  # type: ignore[arg-type]
        if kind is not None:
            return GENTLE[kind]
    if action.dest in SEMANTIC:
        return SEMANTIC[action.dest]
    if action.choices:
        return st.one_of(st.sampled_from([str(c) for c in action.choices]), TEXT)
    if action.type is float:
        return NUMBER
    if action.type is int:
        return COUNT
    if action.type is Path:
        return PATH
    return st.one_of(NUMBER, TEXT)


def tokens_for(action: argparse.Action, gentle: bool = False) -> st.SearchStrategy[list[str]]:
    """The tokens of one occurrence of an option: the flag and its values (sometimes the wrong number)."""
    flag = st.sampled_from(action.option_strings)
    if action.nargs == 0:
        return flag.map(lambda f: [f])
    count = action.nargs if isinstance(action.nargs, int) else 1
    wrong = st.just(count) if gentle else st.sampled_from([count, count, count, count, count - 1, count + 1])
    values = wrong.flatmap(lambda n: st.lists(value_strategy(action, gentle), min_size=max(0, n), max_size=max(0, n)))

    def join(flag: str, values: list[str], attached: bool) -> list[str]:
        # "--vmax=-inf": how a value that starts with "-" reaches the option instead of reading as a flag
        if attached and len(values) == 1 and flag.startswith("--"):
            return [f"{flag}={values[0]}"]
        return [flag, *values]

    return st.builds(join, flag, values, st.booleans())


def options(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    return [a for a in parser._actions if a.option_strings and not isinstance(a, argparse._HelpAction)]


@st.composite
def generic_argv(draw: st.DrawFn, name: str) -> list[str]:
    """Every required option, a random subset of the others, in random order, sometimes a stray token."""
    actions = options(PARSERS[name])
    chosen = [a for a in actions if a.required or draw(st.booleans())]
    parts = [draw(tokens_for(a)) for a in draw(st.permutations(chosen))]
    if draw(st.integers(0, 9)) == 0:
        parts.insert(draw(st.integers(0, len(parts))), [draw(st.sampled_from(["junk", "-x", "--", "--help", "-"]))])
    return [name, *(t for part in parts for t in part)]


# A valid invocation of each known subcommand within the fuzz's budget, to mutate. ``steps`` has none here: its
# valid run plans a whole cycle (2–3 s), so mutating one would add about half a minute to each CI run, and its
# options are reached by the generic vectors and its outputs checked by tests/cycle/test_steps.py.
VALID = {
    "urdf": ["urdf", "-o", "out.urdf", "--mass-model", "adams"],
    "mjcf": ["mjcf", "--timestep", "2e-4", "-o", "out.xml"],
    "torques": ["torques", "--trajectory", "1", "--methods", "lagrange", "-o", "out.csv"],
    "workspace": ["workspace", "--step-deg", "30", "--cell-m", "0.1", "--json", "-o", "out.npz"],
    "view": ["view", "--trajectory", "3", "--fps", "10", "--html", "out.html"],
    "validate": ["validate", "--out", "val", "--trajectories", "1", "--quiet"],
    "cycle": ["cycle", "--pick", "-0.1525", "0", "-0.6", "--place", "0.1525", "0", "-0.6", "--points", "40",
              "--json", "-o", "out.csv"],
    "control": ["control", "--trajectory", "1", "--controller", "pd", "--timestep", "1e-3", "--hold", "0.02",
                "--json", "-o", "out.csv"],
    "design": ["design", "--trials", "1", "--json", "-o", "out.csv"],
    "ros-package": ["ros-package", "pkg"],
    "record": ["record", "--trajectory", "3", "--dt", "0.01", "-o", "out.mcap"],
    "ik": ["ik", "0.1", "0", "-0.6", "--json"],
    "fk": ["fk", "0.2", "0.3", "0.4", "--json"],
    "calibrate": ["calibrate", "--plan", "8", "--candidates", "200", "-o", "out.csv", "--json"],
    "identify": ["identify", "data.csv", "-o", "out.toml", "--json"],
    "line": ["line", "line.toml", "--sweep", "arrival=200:400:2", "--strategy", "share", "--json", "-o", "out.csv"],
    "completion": ["completion", "bash"],
}
REFUSED_BY_THE_BUDGET = {"validate", "design"}
"""Valid invocations whose smallest run needs more than the fuzz's budget: fuzzed up to their refusal."""
ANSWER_IS_NO = {"design": "delta-pin design: no design in the bounds holds the "}
"""Subcommands with a documented exit 1 for a valid run whose answer is no, and the start of the last stderr line
that says so (``design``: no feasible trial, e.g. ``--trials 1 --cylinder 0.31 0.05 --points 20 --energy-points 20
--picks-per-min 1000``, within the budget). Such a run has written its outputs, like a run that exits 0."""


@st.composite
def mutated_argv(draw: st.DrawFn, name: str, gentle: bool = False) -> list[str]:
    """A valid invocation with one option replaced by a drawn occurrence, or one added (``gentle``: a
    plausible value, so that many stay valid and run)."""
    argv = list(VALID[name])
    actions = options(PARSERS[name])
    action = draw(st.sampled_from(actions))
    occurrence = draw(tokens_for(action, gentle))
    present = [i for i, token in enumerate(argv) if token in action.option_strings]
    if present and draw(st.booleans()):
        start = present[0]
        count = action.nargs if isinstance(action.nargs, int) else (0 if action.nargs == 0 else 1)
        argv[start:start + 1 + count] = occurrence
    else:
        argv += occurrence
    return argv


IN_OUT = {  # an input option and an output option of commands that read tables or parameter files
    "ik": ["ik", "--input", "IN", "-o", "OUT"], "fk": ["fk", "--input", "IN", "-o", "OUT"],
    "calibrate": ["calibrate", "IN", "-o", "OUT"], "identify": ["identify", "IN", "-o", "OUT"],
    "urdf": ["urdf", "--params", "IN", "-o", "OUT"],
    "torques": ["torques", "--trajectory", "1", "--methods", "lagrange", "--params", "IN", "-o", "OUT"],
}
IN_OUT_NAMES = ["points.csv", "angles.csv", "excel.csv", "twice.csv", "huge.csv", "data.csv", "robot.toml",
                "bom.toml", *LINKS, *SPELLINGS, "out.csv", "out.toml", "out.xml"]


def in_out_argv(name: str) -> st.SearchStrategy[list[str]]:
    """``IN_OUT[name]`` with its input and output drawn from the fixtures, their links and spellings (often one
    file under two names: the run must be refused, the file untouched)."""
    def fill(given: str, output: str) -> list[str]:
        return [given if word == "IN" else output if word == "OUT" else word for word in IN_OUT[name]]

    names = st.sampled_from(IN_OUT_NAMES)
    return st.builds(fill, names, names)


@st.composite
def positional_argv(draw: st.DrawFn, name: str) -> list[str]:
    """The subcommand with a drawn value for each positional argument (for one without options to mutate)."""
    positionals = [a for a in PARSERS[name]._actions if not a.option_strings]
    return [name, *(draw(value_strategy(a)) for a in positionals)]


def argv_strategy(name: str) -> st.SearchStrategy[list[str]]:
    if name in VALID and options(PARSERS[name]):
        base = st.one_of(generic_argv(name), mutated_argv(name), mutated_argv(name, gentle=True))
    elif name in VALID:  # nothing but positionals to vary (completion SHELL)
        base = st.one_of(generic_argv(name), positional_argv(name))
    else:
        base = generic_argv(name)
    if name in IN_OUT:
        base = st.one_of(base, in_out_argv(name))
    dests = {a.dest for a in options(PARSERS[name])}

    def finish(argv: list[str], samples: str, memory: str) -> list[str]:
        if name == "view" and "--html" not in argv:  # never the live viewer: it serves until Ctrl-C
            argv = [*argv, "--html", "out.html"]
        if "max_samples" in dests:  # last, so they win over any drawn earlier
            argv = [*argv, "--max-samples", samples, "--max-memory-gb", memory]
        return argv

    samples = st.one_of(st.just(str(MAX_SAMPLES)), st.integers(1, MAX_SAMPLES).map(str))
    memory = st.one_of(st.just("0.5"), st.floats(1e-3, 0.5).map(str))
    return st.builds(finish, base, samples, memory)


# ---------------------------------------------------------------------------- the sandbox
class OverBudget(BaseException):  # not an Exception: nothing in the command may catch it
    """A run took longer than the time budget."""


@dataclass
class Outcome:
    code: int
    out: str
    err: str


class Sandbox:
    """A scratch working directory with the fixtures, and the checks of the promise around one run."""

    def __init__(self, root: Path) -> None:
        self.root = root
        for name, content in FIXTURES.items():
            path = root / name
            if content is None:
                path.mkdir()
            elif content == "FIFO":
                os.mkfifo(path)
            else:
                path.write_bytes(content.encode("utf-8", "surrogateescape"))
        for name in LINKS:
            self.link(name)
        self.fixtures = self.snapshot()

    def link(self, name: str) -> None:
        """Make the link fixture ``name`` (again: a restored symbolic link gets its first time back)."""
        target, hard = LINKS[name]
        path = self.root / name
        if path.is_symlink() or path.exists():
            path.unlink()
        if hard:
            os.link(self.root / target, path)
        else:
            os.symlink(target, path)
            if hasattr(self, "fixtures"):
                os.utime(path, ns=(self.fixtures[name][2],) * 2, follow_symlinks=False)

    def snapshot(self) -> dict[str, tuple[bool, int, int]]:
        """Relative path → (a directory, size, modification time); a directory's own size and time change
        with its entries, which the entries themselves already show."""
        out = {}
        for path in self.root.rglob("*"):
            info = path.lstat()
            is_dir = path.is_dir() and not path.is_symlink()
            out[str(path.relative_to(self.root))] = (is_dir, 0 if is_dir else info.st_size,
                                                     0 if is_dir else info.st_mtime_ns)
        return out

    def replaced(self, argv: list[str], changed: set[str]) -> set[str]:
        """The changed fixtures ``argv`` names as ``-o``/``--output`` (writing through a symbolic link replaces its
        target), unless it also names them, by any name, as an input; they are restored, content and time."""
        places = {i + 1 for i, token in enumerate(argv[:-1]) if token in ("-o", "--output")}
        named = {os.path.normpath(argv[i]) for i in places}
        named |= {os.path.normpath(token.split("=", 1)[1]) for token in argv if token.startswith("--output=")}
        named |= {LINKS[n][0] for n in named if n in LINKS and not LINKS[n][1]}
        given = {os.path.normpath(token.split("=", 1)[1] if token.startswith("--") and "=" in token else token)
                 for i, token in enumerate(argv) if i not in places and i and not token.startswith("--output=")}

        def same(name: str) -> set[str]:  # a fixture and its links
            root = LINKS[name][0] if name in LINKS else name
            return {root, *(n for n, (target, _) in LINKS.items() if target == root)}

        inputs = {alias for name in given for alias in same(name)}
        restored = {k for k in changed if k in named and k not in inputs and k != "fifo"
                    and (isinstance(FIXTURES.get(k), str) or k in LINKS)}
        for rel in restored:
            if rel in LINKS:
                self.link(rel)
                continue
            path = self.root / rel
            path.write_bytes(str(FIXTURES[rel]).encode("utf-8", "surrogateescape"))
            os.utime(path, ns=(self.fixtures[rel][2], self.fixtures[rel][2]))
            for name, (target, hard) in LINKS.items():  # the rename gave the file a new inode: link it again
                if hard and target == rel:
                    self.link(name)
        return restored

    def clean(self) -> None:
        for rel in sorted(set(self.snapshot()) - set(self.fixtures), key=len, reverse=True):
            path = self.root / rel
            if path.is_dir() and not path.is_symlink():
                for child in sorted(path.rglob("*"), key=lambda p: len(str(p)), reverse=True):
                    child.rmdir() if child.is_dir() else child.unlink()
                path.rmdir()
            elif path.exists() or path.is_symlink():
                path.unlink()

    def run(self, argv: list[str], interrupt: tuple[int, float] | None = None) -> Outcome:
        """Run ``argv`` in this process (as the entry runs it: signals handled), sending ``interrupt`` —
        (signal, after how many seconds) — unless the run ended before."""
        out, err = io.StringIO(), io.StringIO()

        def over(signum: int, frame: object) -> None:
            raise OverBudget(f"{argv} ran longer than {TIME_BUDGET_S} s")

        previous = signal.signal(signal.SIGALRM, over)
        signal.setitimer(signal.ITIMER_REAL, TIME_BUDGET_S)
        codes: list[int] = []
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), interrupts.installed():
                sender = Interrupter(*interrupt) if interrupt else None
                try:
                    try:
                        if sender is not None:
                            sender.arm()  # at least 10 ms before the signal: main has started by then
                        codes.append(main(argv))
                    except SystemExit as exc:  # --help, --version
                        codes.append(int(exc.code or 0))
                    finally:
                        if sender is not None:
                            sender.disarm()
                    time.sleep(0.001)  # a signal sent just before the disarming is handled here
                except KeyboardInterrupt:
                    if not codes:  # it escaped main: a broken promise
                        raise
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
            signal.signal(signal.SIGALRM, previous)
        return Outcome(codes[0], out.getvalue(), err.getvalue())

    def check(self, argv: list[str], interrupt: tuple[int, float] | None = None) -> Outcome:
        try:
            result = self.run(argv, interrupt)
            after = self.snapshot()
            stopped = interrupt is not None and result.code == 128 + interrupt[0]
            last_line = (result.err.strip().splitlines() or [""])[-1]
            no = ANSWER_IS_NO.get(argv[0]) if argv else None
            answered_no = result.code == 1 and no is not None and last_line.startswith(no)
            assert result.code in (0, 2) or stopped or answered_no, f"{argv}: exit {result.code}\n{result.err}"
            assert "Traceback" not in result.err, f"{argv}: {result.err}"
            assert "numerical failure" not in result.err, f"{argv}: the safety net fired: {result.err}"
            changed = {k for k in self.fixtures if after.get(k) != self.fixtures[k]}
            if result.code != 2:  # a run that wrote may replace a fixture it was told to write (-o robot.toml)
                changed -= self.replaced(argv, changed)
            assert not changed, f"{argv} changed or removed {changed}"
            created = set(after) - set(self.fixtures)
            if result.code == 2:
                lines = result.err.strip().splitlines()
                assert len(lines) == 1 and lines[0].startswith("delta-pin"), f"{argv}: {result.err!r}"
                assert not created, f"{argv} failed but left {created}"
            else:
                leftovers = [c for c in created if re.search(r"(^|/)\..*\.tmp", c)]
                assert not leftovers, f"{argv} left temporary files {leftovers}"
            if stopped:  # its warnings may come before; the last line says it was stopped, and nothing after it
                word = "terminated" if interrupt[0] == signal.SIGTERM else "interrupted"
                assert result.err.endswith(f"delta-pin: {word}\n"), f"{argv}: {result.err!r}"
            return result
        finally:
            self.clean()


class Interrupter:
    """Sends ``signum`` to this process ``delay_s`` seconds after :meth:`arm` (from a timer thread started before,
    so that starting it is not part of the run), unless disarmed first."""

    def __init__(self, signum: int, delay_s: float) -> None:
        self.signum = signum
        self.delay_s = delay_s
        self._lock = threading.Lock()
        self._armed = True
        self._go = threading.Event()
        self._thread = threading.Thread(target=self._fire, daemon=True)
        self._thread.start()

    def arm(self) -> None:
        self._go.set()

    def _fire(self) -> None:
        self._go.wait()
        time.sleep(self.delay_s)
        with self._lock:
            if self._armed:
                os.kill(os.getpid(), self.signum)

    def disarm(self) -> None:
        with self._lock:
            self._armed = False
        self._go.set()


@contextlib.contextmanager
def sandbox() -> Iterator[Sandbox]:
    previous = Path.cwd()
    with tempfile.TemporaryDirectory(prefix="delta-pin-fuzz-") as tmp:
        root = Path(tmp)
        os.chdir(root)
        try:
            yield Sandbox(root)
        finally:
            os.chdir(previous)


# ---------------------------------------------------------------------------- the tests
INTERRUPT = st.one_of(st.none(), st.none(), st.none(), st.none(),
                      st.tuples(st.sampled_from([signal.SIGINT, signal.SIGTERM]), st.floats(0.01, 1.5)))
"""One run in five gets a SIGINT or SIGTERM within its first 1.5 s (most valid runs take about that long), not
before 10 ms: the signal is for the run, not for the few instructions of the sandbox before it."""


@pytest.mark.parametrize("name", sorted(PARSERS))
@pytest.mark.slow
def test_the_promise_holds_for_hostile_argument_vectors(name):
    with sandbox() as box:

        @settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=False,
                  suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                         HealthCheck.filter_too_much])
        @given(argv=argv_strategy(name), interrupt=INTERRUPT)
        def check(argv: list[str], interrupt: tuple[int, float] | None) -> None:
            box.check(argv, interrupt)

        check()


WELL_FORMED_SWEEP = re.compile(r"arrival=\d+:\d+:\d+|robots=\d:\d")  # within range or not


@pytest.mark.slow
def test_the_line_fuzz_draws_every_line_option():
    """``line``'s vectors reach each of its options with several values: both kinds of sweep, well formed and
    not, the strategies, worker counts above the CPUs, and worker counts with a well-formed sweep (the one case
    where they are used)."""
    seen: dict[str, set[str]] = {}
    with_workers: list[str] = []  # the worker counts drawn with a well-formed sweep

    @settings(max_examples=150, database=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
    @given(argv=argv_strategy("line"))
    def draw(argv: list[str]) -> None:
        # each option's value: the token after it, or after its "=" (a count of tokens drawn wrong shows too)
        values = dict(token.split("=", 1) if "=" in token else (token, argv[i + 1])
                      for i, token in enumerate(argv[:-1]) if token.startswith("-"))
        for flag, value in values.items():
            seen.setdefault(flag, set()).add(value)
        if "--workers" in values and WELL_FORMED_SWEEP.fullmatch(values.get("--sweep", "")):
            with_workers.append(values["--workers"])

    draw()
    for flag in ("--sweep", "--strategy", "--workers", "--scheduler", "--rate", "--products", "--seed", "-o",
                 "--events", "--plot", "--html", "--max-samples", "--max-memory-gb"):
        assert len(seen.get(flag, ())) >= 2, f"{flag}: {seen.get(flag)}"
    sweeps = seen["--sweep"]
    assert any(s.startswith("arrival=") and WELL_FORMED_SWEEP.fullmatch(s) for s in sweeps), sweeps
    assert any(s.startswith("robots=") and WELL_FORMED_SWEEP.fullmatch(s) for s in sweeps), sweeps
    assert any(not WELL_FORMED_SWEEP.fullmatch(s) for s in sweeps), sweeps
    # three of the four strategies at least: 150 draws (of every option, valid and hostile) need not hit all four
    assert len(set(PARSERS["line"]._option_string_actions["--strategy"].choices) & seen["--strategy"]) >= 3
    assert any(re.fullmatch(r"\d+", w) and int(w) > CPUS for w in seen["--workers"]), seen["--workers"]
    actions = PARSERS["line"]._option_string_actions
    # their values are drawn from the grammars of their own (0 and -1 workers among them), not as any text
    assert value_strategy(actions["--sweep"]) is SEMANTIC["sweep"]
    assert value_strategy(actions["--workers"]) is SEMANTIC["workers"]
    assert with_workers


LINE_RUN = ["line", "line.toml", "--json", "--max-samples", str(MAX_SAMPLES)]


@pytest.mark.slow
@pytest.mark.parametrize("rate", [["--rate", "5e-324"], ["--sweep", "arrival=5e-324:5e-324:1"]],
                         ids=["rate", "sweep"])
def test_a_subnormal_arrival_rate_is_refused_at_its_source(rate: list[str]) -> None:
    """A hostile value the fuzz draws (``FLOATS_HOSTILE``), here every time: refused in one line naming the stream's
    span (its arrival times would overflow to inf), not by the numerical-failure safety net."""
    with sandbox() as box:
        result = box.check([*LINE_RUN, *rate])
        assert result.code == 2 and "stream rate_per_min 4.94066e-324 with 30 products spans" in result.err, result


@pytest.mark.slow
def test_a_tiny_arrival_rate_is_refused_or_every_product_picked() -> None:
    """30 products a million years apart: the clock (float64 seconds at ~1e15 s) would blur their positions, so the
    rate is refused, never a run that misses most of them on an idle line; a rate whose span is within the bound
    picks every one."""
    with sandbox() as box:
        result = box.check([*LINE_RUN, "--rate", "1e-12"])
        assert result.code == 2 and "more than 1e+07 s (116 days)" in result.err, result
        result = box.check([*LINE_RUN, "--rate", "0.0002"])  # 30 products over 9e6 s: just within
        assert result.code == 0, result
        import json

        run = json.loads(result.out)["runs"][0]
        assert run["missed_fraction"] == 0.0 and run["failed_fraction"] == 0.0, run


SAME_FILE = {  # a valid run that reads a file, with the place of its output: each spelling of that file goes there
    "ik": (["ik", "--input", "points.csv", "-o", "{}"], "points.csv"),
    "fk": (["fk", "--input", "angles.csv", "-o", "{}"], "angles.csv"),
    "identify": (["identify", "data.csv", "-o", "{}", "--json"], "data.csv"),
    "urdf": (["urdf", "--params", "robot.toml", "-o", "{}"], "robot.toml"),
    "mjcf": (["mjcf", "--params", "robot.toml", "-o", "{}"], "robot.toml"),
    "cycle": (["cycle", "--points", "40", "--motor", "motor.toml", "-o", "{}"], "motor.toml"),
}


def spellings(name: str) -> list[str]:
    """Other names of the file ``name`` in the sandbox: itself, two more spellings, the links made to it."""
    return [name, f"./{name}", f"DIR/../{name}", *(link for link, (target, _) in LINKS.items() if target == name)]


@pytest.mark.slow
def test_an_output_that_is_one_of_the_inputs_is_refused():
    with sandbox() as box:

        @settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=False,
                  suppress_health_check=[HealthCheck.too_slow])
        @given(case=st.sampled_from(sorted(SAME_FILE)).flatmap(
            lambda name: st.tuples(st.just(name), st.sampled_from(spellings(SAME_FILE[name][1])))))
        def check(case: tuple[str, str]) -> None:
            name, spelling = case
            template, _ = SAME_FILE[name]
            argv = [token.format(spelling) for token in template]
            result = box.check(argv)
            assert result.code == 2, f"{argv}: exit {result.code}, its input {spelling} overwritten"

        check()


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_interrupted_run_keeps_the_promise(signum):
    """The drawn signals are really sent and handled: a run stopped in its work (the jerk-limited cycle's IPOPT
    solve, seconds long) exits 128 + the signal."""
    with sandbox() as box:
        result = box.check(["cycle", "--max-jerk", "5000", "-o", "out.csv", "--plot", "out.png"], (signum, 0.3))
        assert result.code == 128 + signum


@pytest.mark.parametrize("name", sorted(VALID))
def test_the_valid_invocations_are_valid(name):
    """The mutation bases really are valid (else the fuzz would mostly test one error), and within the budget."""
    with sandbox() as box:
        dests = {a.dest for a in options(PARSERS[name])}
        budget = ["--max-samples", str(MAX_SAMPLES), "--max-memory-gb", "0.5"] if "max_samples" in dests else []
        result = box.check([*VALID[name], *budget])
        if name in REFUSED_BY_THE_BUDGET:  # its smallest run is more than the fuzz's budget: refused, in one line
            assert result.code == 2 and f"more than the budget of {MAX_SAMPLES:,}" in result.err
        else:
            assert result.code == 0, result.err


def test_the_sandbox_catches_a_broken_promise(monkeypatch):
    """The checks can fail: a file left by a failed run, two lines, another exit code, an overlong run."""
    from delta_pin.commands import urdf

    with sandbox() as box:
        def leaves_a_file(self: Sandbox, argv: list[str], interrupt: object = None) -> Outcome:
            (self.root / "partial.csv").write_text("half")
            return Outcome(2, "", "delta-pin: error: x\n")

        for run, message in ((leaves_a_file, "failed but left"),
                             (lambda self, argv, i=None: Outcome(2, "", "delta-pin: a\ndelta-pin: b\n"),
                              "'delta-pin: a"),
                             (lambda self, argv, i=None: Outcome(1, "", ""), "exit 1"),
                             (lambda self, argv, i=None: Outcome(1, "", f"{ANSWER_IS_NO['design']}x\n"), "exit 1"),
                             (lambda self, argv, i=None: Outcome(0, "", "Traceback (most recent call last)"),
                              "Traceback"),
                             (lambda self, argv, i=None: Outcome(130, "", "delta-pin: terminated\n"), "exit 130")):
            with monkeypatch.context() as patch:
                patch.setattr(Sandbox, "run", run)
                with pytest.raises(AssertionError, match=re.escape(message)):
                    box.check(["urdf"])
        with monkeypatch.context() as patch:  # design's documented "no": exit 1 there, and only there
            patch.setattr(Sandbox, "run", lambda self, argv, i=None: Outcome(
                1, "", f"warning: slow\n{ANSWER_IS_NO['design']}Ø 1 × 1 m cylinder at 150 picks/min after 1 trials\n"))
            assert box.check(["design"]).code == 1
            with pytest.raises(AssertionError, match="exit 1"):
                box.check(["cycle"])
        with monkeypatch.context() as patch:  # the wrong word for the signal
            patch.setattr(Sandbox, "run", lambda self, argv, i=None: Outcome(143, "", "delta-pin: interrupted\n"))
            with pytest.raises(AssertionError, match="interrupted"):
                box.check(["urdf"], (signal.SIGTERM, 0.01))
        assert box.snapshot() == box.fixtures  # the failed checks cleaned up after themselves
        monkeypatch.setitem(globals(), "TIME_BUDGET_S", 0.2)
        monkeypatch.setattr(urdf, "run", lambda args: time.sleep(5.0) or 0)
        started = time.perf_counter()
        with pytest.raises(OverBudget):
            box.check(["urdf"])
        assert time.perf_counter() - started < 2.0


def test_the_sandbox_catches_an_output_that_is_an_input(monkeypatch):
    """A run that replaces its input (by another name: a hard link) breaks the promise even with exit 0; writing
    through a symbolic link that no input names is a legitimate output, restored for the next example."""
    def replaces_points(self: Sandbox, argv: list[str], interrupt: object = None) -> Outcome:
        (self.root / "new.csv").write_text("x,y,z\n9,9,9\n")
        os.replace(self.root / "new.csv", self.root / "points.csv")  # as Outputs does: a new inode
        return Outcome(0, "", "")

    with sandbox() as box:
        monkeypatch.setattr(Sandbox, "run", replaces_points)
        with pytest.raises(AssertionError, match=re.escape("changed or removed {'points.csv'}")):
            box.check(["ik", "--input", "hard.csv", "-o", "points.csv"])
        box.check(["ik", "--input", "angles.csv", "-o", "link.csv"])
        assert box.snapshot() == box.fixtures
        assert os.path.samefile(box.root / "hard.csv", box.root / "points.csv")  # linked again
