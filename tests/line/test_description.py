"""The line description and its TOML file: defaults, the example file, refusals naming the value and the limit."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from delta_pin.errors import InvalidParametersError
from delta_pin.line.description import DEFAULT_PLACE, Belt, Camera, Line, Station, Stream


def test_example_file_is_the_defaults() -> None:
    assert Line.example() == Line()
    assert [r.position for r in Line().robots] == [1.0, 2.0, 3.0]
    assert Line().shares == pytest.approx((1 / 3,) * 3)


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "line.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_file_sections_and_relative_robot_files(tmp_path: Path) -> None:
    path = _write(tmp_path, '[belt]\nspeed = 0.3\n[stream]\nlateral = "given"\nlateral_positions = [0.0, 0.05]\n'
                            '[[robot]]\nposition = 1.5\nparams = "robot.toml"\nshare = 1.0\n')
    line = Line.from_toml(path)
    assert line.belt.speed == 0.3 and line.stream.lateral_positions == (0.0, 0.05)
    assert line.robots[0].params == str(tmp_path / "robot.toml")
    assert line.shares == (1.0,)


@pytest.mark.parametrize(("text", "words"), [
    ("[conveyor]\nspeed = 1\n", "unknown line section 'conveyor'; known: belt"),
    ("[belt]\nsped = 1\n", "unknown belt parameter 'sped'; known: speed, width"),
    ("[belt]\nspeed = 9\n", "belt speed must lie in (0, 5] m/s, got 9 m/s"),
    ("[camera]\nnoise = -1\n", "camera noise must lie in [0, 1] m, got -1 m"),
    ("[stream]\narrivals = \"bursty\"\n", "stream arrivals must be one of poisson, regular, got 'bursty'"),
    ("[stream]\ncount = 2.5\n", "stream count must be a whole number, got 2.5"),
    ("[stream]\nlateral = \"given\"\n", "lateral = given needs lateral_positions"),
    ("[stream]\nlateral = \"given\"\nlateral_positions = [0.5]\n", "within ±width/2 = ±0.1 m"),
    ("[[robot]]\nposition = 2\n[[robot]]\nposition = 1\n", "robot positions must increase along the line, got 1 m "
                                                           "after 2 m"),
    ("[[robot]]\nposition = 1\nshare = 0.5\n[[robot]]\nposition = 2\nshare = 0.4\n", "shares must sum to 1"),
    ("[[robot]]\nplace = [0, 0, -0.6]\n", "robot entrys missing: position"),
    ("[camera]\nframe_rate = 1\n", "field_of_view 0.3 m is shorter than the belt travels between two frames "
                                    "(0.5 m"),
    ("[simulation]\nstrategy = \"random\"\n", "strategy must be one of first-come, share, look-ahead"),
    ("[simulation]\nbelt_points = 1\n", "simulation belt_points must lie in [2, 200], got 1"),
    ("[belt]\ndirection_deg = 400\n", "belt direction_deg must lie in [-360°, 360°], got 400°"),
    ("[belt]\ndirection_deg = 45\n", "belt direction must be a multiple of 90°"),
    ("[stream]\nrate_per_min = 1e-3\ncount = 1000\n", "with 1000 products spans 6e+07 s of line time, more than "
                                                       "1e+07 s (116 days)"),
    ("[belt]\ndirection_rpm = 4\n", "unknown belt parameter 'direction_rpm'"),
    ("[[robot]]\nposition = 1\nplace = [0, 0, -0.6]\nplaces = [[0, 0, -0.6]]\n", "place (one point) or places "
                                                                                "(several), not both"),
    ("[[robot]]\nposition = 1\nplaces = [[0, 0]]\n", "robot places: every row needs three numbers, got [0, 0]"),
    ("[[robot]]\nposition = 1\nplaces = []\n", "robot places must be a list of rows of three numbers"),
    ("[[robot]]\nposition = 1\nplaces = [[0, 0, 7]]\n", "every coordinate must be finite and lie in [-5, 5] m, "
                                                          "got [0.0, 0.0, 7.0]"),
    ("[[robot]]\nposition = 1\nplace_order = \"random\"\n", "robot place_order must be one of alternate, "
                                                               "nearest, got 'random'"),
])
def test_bad_files_refused_naming_value_and_limit(tmp_path: Path, text: str, words: str) -> None:
    with pytest.raises(InvalidParametersError) as info:
        Line.from_toml(_write(tmp_path, text))
    assert words in str(info.value)


def test_direct_construction_is_checked() -> None:
    with pytest.raises(InvalidParametersError, match=r"belt width must lie in \(0, 2\] m, got 3 m"):
        Belt(width=3.0)
    with pytest.raises(InvalidParametersError, match="place needs three values"):
        Station(position=1.0, place=(0.0, 0.0))  # type: ignore[arg-type]
    with pytest.raises(InvalidParametersError, match="latency must lie in"):
        Camera(latency=-0.1)
    with pytest.raises(InvalidParametersError, match="a line needs 1 to 50 robots"):
        Line(robots=())
    with pytest.raises(InvalidParametersError, match="lateral_positions are used only with lateral = given"):
        Stream(lateral_positions=(0.0,))


def test_with_robots_and_rate() -> None:
    line = Line(robots=tuple(Station(position=p, share=s) for p, s in ((1.0, 0.5), (2.0, 0.25), (3.0, 0.25))))
    assert line.shares == (0.5, 0.25, 0.25)
    two = line.with_robots(2)
    assert len(two.robots) == 2 and two.shares == (0.5, 0.5)
    assert line.with_rate(120.0).stream.rate_per_min == 120.0
    assert dataclasses.replace(line.stream, rate_per_min=120.0) == line.with_rate(120.0).stream


def test_several_places_and_the_belt_direction_from_a_file(tmp_path: Path) -> None:
    path = _write(tmp_path, "[belt]\ndirection_deg = 180\n[[robot]]\nposition = 1\n"
                            "places = [[0.15, -0.1, -0.6], [0.15, 0.1, -0.6]]\nplace_order = \"nearest\"\n"
                            "[[robot]]\nposition = 2\n")
    line = Line.from_toml(path)
    assert line.belt.direction == pytest.approx(math.pi, abs=1e-15)  # written in degrees, held in rad
    first, second = line.robots
    assert first.place_points == ((0.15, -0.1, -0.6), (0.15, 0.1, -0.6)) and first.place_order == "nearest"
    assert second.place_points == (DEFAULT_PLACE,) and second.place == DEFAULT_PLACE
    with pytest.raises(InvalidParametersError, match="robot places must hold 1 to 20 points, got 21"):
        Station(position=1.0, places=((0.0, 0.0, -0.6),) * 21)
    with pytest.raises(InvalidParametersError, match=r"got \[0.0, nan, -0.6\]"):
        Station(position=1.0, places=((0.0, math.nan, -0.6),))
