"""The line description: the belt, the product stream, the camera, the gripper, the robots along the belt and
how the simulation runs, each a frozen dataclass in SI units checked when made, and the TOML file that holds them
(one table per section, ``[[robot]]`` once per robot; the schema with units is in the user guide's line page).

Coordinates: along the line a point is its arc length s [m] from where the products are put on the belt (s = 0,
where each product is at its arrival time). Every robot has a **line frame**: its base centre the origin, y along
the belt's travel, x across the belt (y turned by −90° about z), z up. Robot k stands at s = ``position``: its line
frame's y is s − position. The belt runs at ``belt.direction`` (an azimuth about +z from +x) in every robot's own
frame (a multiple of 90°), so the line frame is the robot's frame turned by direction − 90°; with the default 90°
(the belt along +y, the conveyor convention of :mod:`delta_pin.cycle.conveyor`) the two are the same. The belt's
centre line is at x = ``belt.centre_x``, z = ``belt.z`` in every line frame, a product lies at a lateral offset
u ∈ [−width/2, width/2] from it (x = centre_x + u), and the place points are given in the line frame too.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._config import DEG, Schema, param, read_toml
from ..errors import InvalidParametersError

#: The assignment strategies (module doc of :mod:`delta_pin.line.strategies`).
STRATEGIES = ("first-come", "share", "look-ahead")

#: How products arrive: a Poisson stream (exponential gaps) or a regular one (equal gaps).
ARRIVALS = ("poisson", "regular")

#: Where products lie across the belt: uniformly over its width, or the given offsets in turn.
LATERAL = ("uniform", "given")

#: Most products one simulation holds (a typo guard: 10⁶ products take minutes).
MAX_PRODUCTS = 1_000_000

#: Most robots on one line.
MAX_ROBOTS = 50

#: Longest expected stream, count·60/rate [s] (116 days of line time): the clock runs in float64 seconds, and at
#: 1e8 s its resolution times the fastest belt (5 m/s) reaches 1e-7 m, a tenth of the picks' 1e-6 m position check.
MAX_SPAN_S = 1e7

#: How a robot with several place points chooses the next one (:class:`Station`).
PLACE_ORDERS = ("alternate", "nearest")

#: The place point of a station that names none, in its line frame [m] (the conveyor task's default place).
DEFAULT_PLACE = (0.1525, 0.0, -0.6)

#: Most place points of one robot.
MAX_PLACES = 20


def _check(schema: Schema, obj: object) -> None:
    values = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}  # type: ignore[arg-type]
    for name, value in values.items():
        spec = schema.specs[name]
        if spec.text and not isinstance(value, str):
            raise InvalidParametersError(f"{schema.subject}{name} must be a string, got {value!r}", name, value)
    schema.check_values({k: v for k, v in values.items() if not schema.specs[k].text and v is not None})


def _choice(label: str, value: str, known: tuple[str, ...]) -> None:
    if value not in known:
        raise InvalidParametersError(f"{label} must be one of {', '.join(known)}, got {value!r}", label, value)


def _integer(label: str, value: object, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not float(value).is_integer():
        raise InvalidParametersError(f"{label} must be a whole number, got {value!r}", label, value)
    if not low <= value <= high:
        raise InvalidParametersError(f"{label} must lie in [{low}, {high}], got {int(value)}", label, value)
    return int(value)


def quarter_turns(direction: float) -> int:
    """The turn ρ = direction − 90° from a robot's frame to its line frame (module doc) in quarter turns, 0 … 3.

    Raises:
        InvalidParametersError: ``direction`` [rad] not a multiple of 90° (within 1e-9 rad): every robot's
            workspace box (given or derived) is axis-aligned in its own frame, and a box turned otherwise is no box.
    """
    quarters = (direction - math.pi / 2) / (math.pi / 2)
    turns = round(quarters)
    if abs(quarters - turns) * math.pi / 2 > 1e-9:
        raise InvalidParametersError(
            f"belt direction must be a multiple of 90° in the robots' frames (every robot's workspace box is "
            f"axis-aligned in its own frame, and a turned box is no box), got {math.degrees(direction):g}°",
            "direction", direction)
    return turns % 4


@dataclass(frozen=True)
class Belt:
    """The pick belt [SI]: its speed, its width, its centre line in the line frames, its direction in the robots'
    frames (module doc)."""

    speed: float = param("m/s", "belt speed (along +y of every line frame)", 0.5, low=0.0, low_open=True,
                         high=5.0)
    width: float = param("m", "belt width; products lie within ±width/2 of the centre line", 0.2, low=0.0,
                         low_open=True, high=2.0)
    centre_x: float = param("m", "the belt's centre line x in each line frame", -0.1525, low=-5.0, high=5.0)
    z: float = param("m", "the belt's (the pick's) height z in each line frame", -0.6, low=-5.0, high=5.0)
    direction: float = param("rad", "azimuth of the belt's travel in every robot's own frame, about +z from +x, a "
                             "multiple of 90° (90°: along +y, the line frame is the robot's)", math.pi / 2,
                             suffix=DEG, low=-2.0 * math.pi, high=2.0 * math.pi)

    def __post_init__(self) -> None:
        _check(BELT, self)
        quarter_turns(self.direction)


@dataclass(frozen=True)
class Stream:
    """The product stream: rate, arrival law, lateral positions, how many, the seed, the product's mass [SI].

    ``lateral_positions`` [m] (offsets from the centre line, taken in turn) only with ``lateral = "given"``."""

    rate_per_min: float = param("1/min", "mean arrival rate, products per minute", 300.0, low=0.0, low_open=True,
                                high=1e5)
    arrivals: str = param("", "poisson (exponential gaps) or regular (equal gaps)", "poisson")
    lateral: str = param("", "uniform (over the belt's width) or given (lateral_positions in turn)", "uniform")
    lateral_positions: tuple[float, ...] = field(default=(), metadata={"spec": param(
        "m", "lateral offsets from the centre line, taken in turn (lateral = given)").metadata["spec"]})
    count: int = param("1", "products in the run", 2000, low=1, high=MAX_PRODUCTS)
    seed: int = param("1", "seed of the stream's and the camera's random numbers", 1, low=0, high=2**63 - 1)
    payload: float = param("kg", "the product's mass", 1.0, low=0.0, high=100.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "count", _integer("stream count", self.count, 1, MAX_PRODUCTS))
        object.__setattr__(self, "seed", _integer("stream seed", self.seed, 0, 2**63 - 1))
        _choice("stream arrivals", self.arrivals, ARRIVALS)
        _choice("stream lateral", self.lateral, LATERAL)
        values = self.lateral_positions
        if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
            raise InvalidParametersError(f"stream lateral_positions must be a list of numbers [m], got {values!r}",
                                         "lateral_positions", values)
        items = tuple(values)
        for v in items:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InvalidParametersError(f"stream lateral_positions must be finite numbers [m], got {v!r}",
                                             "lateral_positions", v)
        object.__setattr__(self, "lateral_positions", tuple(float(v) for v in items))
        if self.lateral == "given" and not items:
            raise InvalidParametersError("stream lateral = given needs lateral_positions (at least one, m)",
                                         "lateral_positions", values)
        if self.lateral == "uniform" and items:
            raise InvalidParametersError("stream lateral_positions are used only with lateral = given, got "
                                         f"{len(items)} with lateral = uniform", "lateral_positions", values)
        _check(STREAM, self)


@dataclass(frozen=True)
class Camera:
    """The camera upstream of the robots and the belt encoder that tracks what it saw [SI]."""

    position: float = param("m", "start of the field of view along the line (products are put on at s = 0)", 0.0,
                            low=0.0, high=1e3)
    field_of_view: float = param("m", "length of the field of view along the belt", 0.3, low=0.0, low_open=True,
                                 high=10.0)
    frame_rate: float = param("Hz", "frames per second", 30.0, low=0.0, low_open=True, high=1e4)
    latency: float = param("s", "detection latency: a frame's products are known this long after it", 0.05,
                           low=0.0, high=10.0)
    noise: float = param("m", "position noise σ of a detection, on each axis (x across, y along the belt)", 0.0,
                         low=0.0, high=1.0)
    encoder_resolution: float = param("m", "belt travel per encoder count (0: exact tracking)", 0.0, low=0.0,
                                      high=0.1)

    def __post_init__(self) -> None:
        _check(CAMERA, self)


@dataclass(frozen=True)
class Gripper:
    """The gripper [SI]: how long it moves with the product, the position error it tolerates, the lift."""

    grip_time: float = param("s", "how long the platform moves with the product at the pick", 0.05, low=1e-3,
                             high=10.0)
    tolerance: float = param("m", "largest position error (in the belt's plane) at the gripper that still picks",
                             0.005, low=0.0, low_open=True, high=1.0)
    height: float = param("m", "lift above the pick and place", 0.025, low=0.0, low_open=True, high=1.0)

    def __post_init__(self) -> None:
        _check(GRIPPER, self)


@dataclass(frozen=True)
class Station:
    """One robot along the belt: where it stands, where it places, its share, its robot and motor files.

    ``place`` (one point) or ``places`` (several, rows of three): where it puts the products, in its line frame
    [m] (neither: :data:`DEFAULT_PLACE`); with several, ``place_order`` says which comes next: ``alternate`` (each
    in turn, as trays are filled evenly) or ``nearest`` (the one the loaded leg reaches first from that pick). A
    place belt (``place_belt_speed`` > 0) runs through every place point. ``params``/``motor``: paths of a robot
    and a motor file ("" : the thesis robot, the example motor), relative to the line file when read from one.
    ``share``: its fraction of the products for the ``share`` strategy (None: an equal share).

    Raises:
        InvalidParametersError: both ``place`` and ``places``; no place or more than :data:`MAX_PLACES`; a place
            coordinate not finite or outside [−5, 5] m; an unknown ``place_order``; the checks of every field.
    """

    position: float = param("m", "the robot's position s along the line (its line frame's y = 0)", low=0.0,
                            high=1e3)
    place: tuple[float, float, float] | None = param("m", "the place point in the robot's line frame (default "
                                                     "[0.1525, 0, -0.6])", None, size=3, low=-5.0, high=5.0)
    places: tuple[tuple[float, float, float], ...] | None = param(
        "m", "several place points in the line frame, rows of three (instead of place)", None, columns=3, low=-5.0,
        high=5.0)
    place_order: str = param("", "with several places: alternate (in turn) or nearest (the shortest loaded leg)",
                             "alternate")
    place_belt_speed: float = param("m/s", "speed of a place belt along +y through the places (0: fixed trays)",
                                    0.0, low=0.0, high=5.0)
    share: float | None = param("1", "fraction of the products for the share strategy (default: equal)", None,
                                low=0.0, low_open=True, high=1.0)
    params: str = param("", "robot file (\"\": the thesis robot)", "")
    motor: str = param("", "motor file (\"\": the example motor)", "")

    def __post_init__(self) -> None:
        place = self.place
        if place is not None:
            if isinstance(place, (str, bytes)) or not hasattr(place, "__len__") or len(place) != 3:
                raise InvalidParametersError(f"robot place needs three values [m], got {place!r}", "place", place)
            object.__setattr__(self, "place", tuple(float(v) for v in place))
        if self.places is not None:
            if place is not None:
                raise InvalidParametersError("a robot takes place (one point) or places (several), not both",
                                             "places", self.places)
            rows = STATION.coerce("places", self.places)
            if not 1 <= len(rows) <= MAX_PLACES:
                raise InvalidParametersError(f"robot places must hold 1 to {MAX_PLACES} points, got {len(rows)}",
                                             "places", len(rows))
            spec = STATION.specs["places"]  # a table's values are checked here: check_values skips tables
            for row in rows:
                if not all(math.isfinite(v) and spec.contains(v) for v in row):
                    raise InvalidParametersError(f"robot places: every coordinate must be finite and lie in "
                                                 f"{spec.range_text()}, got {list(row)}", "places", row)
            object.__setattr__(self, "places", rows)
        elif place is None:
            object.__setattr__(self, "place", DEFAULT_PLACE)
        _choice("robot place_order", self.place_order, PLACE_ORDERS)
        _check(STATION, self)

    @property
    def place_points(self) -> tuple[tuple[float, float, float], ...]:
        """The robot's place points in its line frame [m], (P, 3) as tuples."""
        if self.places is not None:
            return tuple((r[0], r[1], r[2]) for r in self.places)
        return (self.place,) if self.place is not None else (DEFAULT_PLACE,)


@dataclass(frozen=True)
class Simulation:
    """How the line is simulated: the strategy and the duration table's grids."""

    strategy: str = param("", "first-come, share or look-ahead", "first-come")
    lateral_points: int = param("1", "duration table: points across the belt", 5, low=2, high=50)
    belt_points: int = param("1", "duration table: points along each robot's pick window", 9, low=2, high=200)
    planner_points: int = param("1", "grid points of each planned leg (the planner's n_points)", 100, low=20,
                                high=5000)

    def __post_init__(self) -> None:
        _choice("simulation strategy", self.strategy, STRATEGIES)
        for name in ("lateral_points", "belt_points", "planner_points"):
            spec = SIMULATION.specs[name]
            object.__setattr__(self, name, _integer(f"simulation {name}", getattr(self, name), int(spec.low or 0),
                                                    int(spec.high or 0)))


BELT = Schema(Belt, "belt ", "belt parameter", "belt", "line file", "line")
STREAM = Schema(Stream, "stream ", "stream parameter", "stream", "line file", "line")
CAMERA = Schema(Camera, "camera ", "camera parameter", "camera", "line file", "line")
GRIPPER = Schema(Gripper, "gripper ", "gripper parameter", "gripper", "line file", "line")
STATION = Schema(Station, "robot ", "robot entry", "robot", "line file", "line")
SIMULATION = Schema(Simulation, "simulation ", "simulation parameter", "simulation", "line file", "line")

#: The file's sections: table name → schema (``robot`` is an array of tables, ``[[robot]]``).
SECTIONS = {"belt": BELT, "stream": STREAM, "camera": CAMERA, "gripper": GRIPPER, "simulation": SIMULATION,
            "robot": STATION}


def _default_stations() -> tuple[Station, ...]:
    return tuple(Station(position=p) for p in (1.0, 2.0, 3.0))


@dataclass(frozen=True)
class Line:
    """A picking line: a belt, a product stream, a camera, a gripper, robots along the belt, how it is simulated.

    The defaults are the example line (``delta_pin/data/lines/example.toml``): three thesis robots with the example
    motor 1 m apart on a 0.5 m/s belt, 300 products/min, a camera at the line's start.

    Raises:
        InvalidParametersError: a bad section (its own checks); no robot or more than :data:`MAX_ROBOTS`; robots
            not in increasing positions; shares given for some robots only or not summing to 1; a field of view
            shorter than the belt travels between two frames (a product could pass unseen); a stream spanning more
            than :data:`MAX_SPAN_S` of line time.
    """

    belt: Belt = field(default_factory=Belt)
    stream: Stream = field(default_factory=Stream)
    camera: Camera = field(default_factory=Camera)
    gripper: Gripper = field(default_factory=Gripper)
    robots: tuple[Station, ...] = field(default_factory=_default_stations)
    simulation: Simulation = field(default_factory=Simulation)

    def __post_init__(self) -> None:
        for name, cls in (("belt", Belt), ("stream", Stream), ("camera", Camera), ("gripper", Gripper),
                          ("simulation", Simulation)):
            if not isinstance(getattr(self, name), cls):
                raise InvalidParametersError(f"line {name} must be a {cls.__name__}, got "
                                             f"{type(getattr(self, name)).__name__}", name, getattr(self, name))
        robots = tuple(self.robots)
        if not 1 <= len(robots) <= MAX_ROBOTS or not all(isinstance(r, Station) for r in robots):
            raise InvalidParametersError(f"a line needs 1 to {MAX_ROBOTS} robots (Station), got {len(robots)}",
                                         "robots", len(robots))
        object.__setattr__(self, "robots", robots)
        for a, b in itertools.pairwise(robots):
            if not b.position > a.position:
                raise InvalidParametersError(f"robot positions must increase along the line, got {b.position:g} m "
                                             f"after {a.position:g} m", "position", b.position)
        shares = [r.share for r in robots]
        if any(s is not None for s in shares):
            if any(s is None for s in shares):
                raise InvalidParametersError("robot share must be given for every robot or for none", "share", None)
            total = math.fsum(s for s in shares if s is not None)
            if abs(total - 1.0) > 1e-6:
                raise InvalidParametersError(f"robot shares must sum to 1 (within 1e-6), got {total:.6g}", "share",
                                             total)
        span = 60.0 * self.stream.count / self.stream.rate_per_min
        if not span <= MAX_SPAN_S:
            raise InvalidParametersError(
                f"stream rate_per_min {self.stream.rate_per_min:g} with {self.stream.count} products spans "
                f"{span:.3g} s of line time, more than {MAX_SPAN_S:g} s (116 days): the clock's resolution would "
                "blur the products' positions on the belt; raise the rate or take fewer products", "rate_per_min",
                self.stream.rate_per_min)
        travel = self.belt.speed / self.camera.frame_rate
        if self.camera.field_of_view < travel:
            raise InvalidParametersError(
                f"camera field_of_view {self.camera.field_of_view:g} m is shorter than the belt travels between two "
                f"frames ({travel:g} m at {self.belt.speed:g} m/s, {self.camera.frame_rate:g} Hz): a product could "
                "pass unseen", "field_of_view", self.camera.field_of_view)
        lateral = self.stream.lateral_positions
        if any(abs(u) > self.belt.width / 2 for u in lateral):
            worst = max(lateral, key=abs)
            raise InvalidParametersError(f"stream lateral_positions must lie within ±width/2 = "
                                         f"±{self.belt.width / 2:g} m of the centre line, got {worst:g} m",
                                         "lateral_positions", worst)

    @property
    def shares(self) -> tuple[float, ...]:
        """Each robot's fraction for the ``share`` strategy [1] (equal where none is given)."""
        if self.robots[0].share is None:
            return tuple(1.0 / len(self.robots) for _ in self.robots)
        return tuple(float(r.share) for r in self.robots if r.share is not None)

    def replace(self, **sections: Any) -> Line:
        """A copy with some sections (or ``robots``) replaced (checked)."""
        return dataclasses.replace(self, **sections)

    def with_robots(self, n: int) -> Line:
        """The line with its first ``n`` robots (the shares, if any, made equal)."""
        robots = tuple(dataclasses.replace(r, share=None) for r in self.robots[:n])
        return dataclasses.replace(self, robots=robots)

    def with_rate(self, rate_per_min: float) -> Line:
        """The line at another arrival rate [1/min]."""
        return dataclasses.replace(self, stream=dataclasses.replace(self.stream, rate_per_min=rate_per_min))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], base_dir: Path | None = None) -> Line:
        """A line from a TOML document's tables (module doc); robot and motor file names relative to ``base_dir``.

        Raises:
            InvalidParametersError: an unknown section or key (listing the known ones), a value of the wrong type or
                out of range (naming it, the value and the range), the checks of :class:`Line`.
        """
        if not isinstance(data, Mapping):
            raise InvalidParametersError(f"a line must be a mapping of sections, got {type(data).__name__}", "line",
                                         data)
        unknown = [k for k in data if k not in SECTIONS]
        if unknown:
            raise InvalidParametersError(f"unknown line section {unknown[0]!r}; known: {', '.join(SECTIONS)}",
                                         str(unknown[0]), data[unknown[0]])
        made: dict[str, Any] = {}
        for name, schema in SECTIONS.items():
            if name not in data:
                continue
            raw = data[name]
            entries = raw if name == "robot" else [raw]
            if name == "robot" and not isinstance(raw, list):
                raise InvalidParametersError("robot must be an array of tables ([[robot]] once per robot)", "robot",
                                             raw)
            objs = []
            for entry in entries:
                if not isinstance(entry, dict):
                    raise InvalidParametersError(f"[{name}] must be a table, got {entry!r}", name, entry)
                entry = dict(entry)
                extra = {}
                if name == "stream" and "lateral_positions" in entry:
                    extra["lateral_positions"] = entry.pop("lateral_positions")
                values = schema.normalise(entry)
                schema.check_complete(values)
                schema.check_values({k: v for k, v in values.items() if not schema.specs[k].text},
                                    schema.written(entry))
                if name == "robot" and base_dir is not None:
                    for key in ("params", "motor"):
                        if values.get(key):
                            values[key] = str(base_dir / values[key])
                objs.append(schema.cls(**values, **extra))
            made["robots" if name == "robot" else name] = tuple(objs) if name == "robot" else objs[0]
        return cls(**made)

    @classmethod
    def from_toml(cls, path: str | Path) -> Line:
        """A line from a TOML file (the sections of the module doc)."""
        path = Path(path)
        return cls.from_dict(read_toml(path, "line file", "line"), path.parent)

    @classmethod
    def example(cls) -> Line:
        """The packaged example line (``delta_pin/data/lines/example.toml``)."""
        from importlib.resources import as_file, files

        with as_file(files("delta_pin") / "data" / "lines" / "example.toml") as path:
            return cls.from_toml(path)
