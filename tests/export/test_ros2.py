"""The ROS 2 description package: package.xml by catkin_pkg's own parser, CMakeLists.txt's install rules,
the launch file's logic run against recording stand-ins of the launch API, the RViz configuration, and
the URDF byte for byte against ``delta-pin urdf``."""

from __future__ import annotations

import ast
import re
import sys
import types
from pathlib import Path

import pytest
import yaml
from catkin_pkg.package import parse_package_string

from delta_pin import InvalidParametersError
from delta_pin.cli import main
from delta_pin.export.recording import TOPIC_DESCRIPTION, TOPIC_PATH
from delta_pin.export.ros2 import (
    DEFAULT_NAME,
    INSTALLED_DIRECTORIES,
    LAUNCH_FILE,
    RVIZ_FILE,
    check_package_name,
    package_files,
    write_package,
)


def run(argv: list[str], capsys) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def package(tmp_path_factory) -> Path:
    """The package of the thesis robot with the distributed mass model and one parameter changed, via the CLI."""
    out = tmp_path_factory.mktemp("ws") / "src" / DEFAULT_NAME
    out.parent.mkdir()  # a colcon workspace's src: an output's directory must exist
    assert main(["ros-package", str(out), "--mass-model", "distributed", "--set", "L1=0.6"]) == 0
    return out


# ---------------------------------------------------------------------------- package.xml, CMakeLists.txt
def test_package_xml_is_a_valid_format_3_ament_cmake_package(package):
    warnings: list[str] = []
    pkg = parse_package_string((package / "package.xml").read_text(encoding="utf-8"), warnings=warnings)
    pkg.validate(warnings=warnings)
    assert warnings == []
    assert pkg.package_format == 3 and pkg.name == DEFAULT_NAME and pkg.get_build_type() == "ament_cmake"
    assert [d.name for d in pkg.buildtool_depends] == ["ament_cmake"]
    runs = {d.name for d in pkg.exec_depends}
    # what the launch file starts or imports
    assert {"robot_state_publisher", "rviz2", "launch", "launch_ros", "ament_index_python", "ros2bag"} <= runs


def test_cmakelists_installs_the_package_directories(package):
    text = (package / "CMakeLists.txt").read_text(encoding="utf-8")
    assert re.search(rf"^project\({DEFAULT_NAME}\b", text, re.M)
    assert "find_package(ament_cmake REQUIRED)" in text and text.rstrip().endswith("ament_package()")
    installed = re.search(r"install\(DIRECTORY ([^\n]+)\n\s*DESTINATION share/\$\{PROJECT_NAME\}\)", text)
    assert installed and installed.group(1).split() == list(INSTALLED_DIRECTORIES)
    assert all((package / d).is_dir() and any((package / d).iterdir()) for d in INSTALLED_DIRECTORIES)
    assert sorted(str(p.relative_to(package)) for p in package.rglob("*") if p.is_file()) == sorted(
        ["package.xml", "CMakeLists.txt", f"urdf/{DEFAULT_NAME}.urdf", LAUNCH_FILE, RVIZ_FILE])


def test_urdf_is_the_bytes_of_delta_pin_urdf(package, tmp_path, capsys):
    urdf = tmp_path / "cli.urdf"
    assert main(["urdf", "--mass-model", "distributed", "--set", "L1=0.6", "-o", str(urdf)]) == 0
    assert (package / "urdf" / f"{DEFAULT_NAME}.urdf").read_bytes() == urdf.read_bytes()
    # and a different option gives different bytes: the comparison can fail
    assert main(["urdf", "--mass-model", "distributed", "-o", str(urdf)]) == 0
    assert (package / "urdf" / f"{DEFAULT_NAME}.urdf").read_bytes() != urdf.read_bytes()


# ---------------------------------------------------------------------------- the launch file
class Action:
    """A stand-in for a launch action, substitution or condition: records what it was made with."""

    def __init__(self, kind: str, *args, **kwargs) -> None:
        self.kind, self.args, self.kwargs = kind, args, kwargs


def launch_modules(share: Path, package_name: str) -> dict[str, types.ModuleType]:
    """Stand-ins for the modules a launch file imports, which exist only in a ROS installation."""

    def share_directory(name: str) -> str:
        assert name == package_name, f"the launch file asks for package {name!r}"
        return str(share)

    def maker(kind: str):
        return lambda *args, **kwargs: Action(kind, *args, **kwargs)

    spec = {
        "ament_index_python": {}, "ament_index_python.packages": {"get_package_share_directory": share_directory},
        "launch": {"LaunchDescription": maker("LaunchDescription")},
        "launch.actions": {"DeclareLaunchArgument": maker("DeclareLaunchArgument"),
                           "ExecuteProcess": maker("ExecuteProcess")},
        "launch.conditions": {"IfCondition": maker("IfCondition"), "UnlessCondition": maker("UnlessCondition")},
        "launch.substitutions": {"LaunchConfiguration": maker("LaunchConfiguration"),
                                 "PythonExpression": maker("PythonExpression")},
        "launch_ros": {}, "launch_ros.actions": {"Node": maker("Node")},
    }
    modules = {}
    for name, members in spec.items():
        module = types.ModuleType(name)
        module.__dict__.update(members)
        modules[name] = module
    return modules


def resolve(value, arguments: dict[str, str]):
    """Evaluate a substitution as launch does: LaunchConfiguration → its value, PythonExpression → eval."""
    if isinstance(value, Action) and value.kind == "LaunchConfiguration":
        return arguments[value.args[0]]
    if isinstance(value, Action) and value.kind == "PythonExpression":
        return str(eval("".join(str(resolve(part, arguments)) for part in value.args[0])))
    if isinstance(value, Action) and value.kind in ("IfCondition", "UnlessCondition"):
        truth = resolve(value.args[0], arguments).lower() == "true"
        return truth if value.kind == "IfCondition" else not truth
    return value


def launched(share: Path, name: str, arguments: dict[str, str], monkeypatch) -> tuple[list[Action], dict]:
    """The actions display.launch.py's generate_launch_description() returns, for these launch arguments,
    keeping only those whose condition holds."""
    for module_name, module in launch_modules(share, name).items():
        monkeypatch.setitem(sys.modules, module_name, module)
    code = compile((share / LAUNCH_FILE).read_text(encoding="utf-8"), str(share / LAUNCH_FILE), "exec")
    scope: dict = {"__name__": "display_launch"}
    exec(code, scope)
    description = scope["generate_launch_description"]()
    assert description.kind == "LaunchDescription"
    actions = description.args[0]
    declared = {a.args[0]: a.kwargs["default_value"] for a in actions if a.kind == "DeclareLaunchArgument"}
    assert set(declared) == {"bag", "use_sim_time"}
    values = {**declared, **arguments}
    return [a for a in actions if a.kind != "DeclareLaunchArgument"
            and ("condition" not in a.kwargs or resolve(a.kwargs["condition"], values))], values


def test_launch_file_compiles_and_names_the_packages_urdf_and_rviz_files(package):
    source = (package / LAUNCH_FILE).read_text(encoding="utf-8")
    tree = ast.parse(source)  # it compiles
    strings = {node.value for node in ast.walk(tree) if isinstance(node, ast.Constant) and isinstance(node.value, str)}
    assert {DEFAULT_NAME, f"{DEFAULT_NAME}.urdf", "display.rviz", "urdf", "rviz"} <= strings
    assert "generate_launch_description" in {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}


def test_launch_without_a_recording_runs_robot_state_publisher_with_the_urdf_and_rviz(package, monkeypatch):
    actions, values = launched(package, DEFAULT_NAME, {}, monkeypatch)
    nodes = {a.kwargs["package"]: a for a in actions if a.kind == "Node"}
    assert set(nodes) == {"robot_state_publisher", "rviz2"} and len(actions) == 2
    (parameters,) = nodes["robot_state_publisher"].kwargs["parameters"]
    assert parameters["robot_description"] == (package / "urdf" / f"{DEFAULT_NAME}.urdf").read_text(encoding="utf-8")
    assert resolve(parameters["use_sim_time"], values) == "False"
    assert nodes["rviz2"].kwargs["arguments"] == ["-d", str(package / RVIZ_FILE)]
    assert (package / RVIZ_FILE).is_file()
    # use_sim_time:=true follows the clock of a recording played by hand
    actions, values = launched(package, DEFAULT_NAME, {"use_sim_time": "true"}, monkeypatch)
    rviz = next(a for a in actions if a.kind == "Node" and a.kwargs["package"] == "rviz2")
    assert resolve(rviz.kwargs["parameters"][0]["use_sim_time"], values) == "True"


def test_launch_with_a_recording_plays_it_node_free(package, monkeypatch):
    actions, values = launched(package, DEFAULT_NAME, {"bag": "/data/t3.mcap"}, monkeypatch)
    kinds = sorted((a.kind, a.kwargs.get("package")) for a in actions)
    assert kinds == [("ExecuteProcess", None), ("Node", "rviz2")]  # no robot_state_publisher
    play = next(a for a in actions if a.kind == "ExecuteProcess")
    command = [resolve(part, values) for part in play.kwargs["cmd"]]
    assert command[:4] == ["ros2", "bag", "play", "/data/t3.mcap"] and "--clock" in command
    rviz = next(a for a in actions if a.kind == "Node")
    assert resolve(rviz.kwargs["parameters"][0]["use_sim_time"], values) == "True"


# ---------------------------------------------------------------------------- RViz
def test_rviz_config_has_the_base_frame_robot_model_and_tf(package):
    config = yaml.safe_load((package / RVIZ_FILE).read_text(encoding="utf-8"))
    manager = config["Visualization Manager"]
    assert manager["Global Options"]["Fixed Frame"] == "base_link"
    displays = {d["Class"]: d for d in manager["Displays"]}
    wanted = {"rviz_default_plugins/RobotModel", "rviz_default_plugins/TF", "rviz_default_plugins/Marker"}
    assert wanted <= set(displays)
    robot = displays["rviz_default_plugins/RobotModel"]
    assert robot["Description Source"] == "Topic"
    # the recording's one-off topics are transient local: RViz must ask for that durability to get them
    for display, topic in ((robot["Description Topic"], TOPIC_DESCRIPTION),
                           (displays["rviz_default_plugins/Marker"]["Topic"], TOPIC_PATH)):
        assert display["Value"] == topic and display["Durability Policy"] == "Transient Local"


# ---------------------------------------------------------------------------- names and outdirs
def test_a_custom_name_names_the_package_and_its_urdf(tmp_path, monkeypatch):
    out = tmp_path / "my_delta"
    written = write_package(out, name="my_delta")
    assert out / "urdf" / "my_delta.urdf" in written
    assert parse_package_string((out / "package.xml").read_text(encoding="utf-8")).name == "my_delta"
    assert "project(my_delta NONE)" in (out / "CMakeLists.txt").read_text(encoding="utf-8")
    actions, _ = launched(out, "my_delta", {}, monkeypatch)
    rsp = next(a for a in actions if a.kwargs.get("package") == "robot_state_publisher")
    assert rsp.kwargs["parameters"][0]["robot_description"] == (out / "urdf" / "my_delta.urdf").read_text()


@pytest.mark.parametrize("name", ["Delta", "1delta", "delta-description", "delta__x", "delta_", "", "dé"])
def test_invalid_package_names_are_refused(name):
    with pytest.raises(InvalidParametersError, match="REP 144"):
        check_package_name(name)
    with pytest.raises(InvalidParametersError):
        package_files(name=name)


def test_a_non_empty_outdir_is_refused_unless_forced(tmp_path, capsys):
    out = tmp_path / "pkg"
    out.mkdir()
    (out / "notes.txt").write_text("mine", encoding="utf-8")
    code, stdout, err = run(["ros-package", str(out)], capsys)
    assert code == 2 and stdout == "" and err.count("\n") == 1 and "Traceback" not in err
    assert "not empty" in err and "--force" in err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]  # nothing written
    assert not list(tmp_path.glob(".delta-pin-*"))  # no scratch directory left
    code, _, err = run(["ros-package", str(out), "--force"], capsys)
    assert code == 0 and err == ""
    assert (out / "notes.txt").read_text(encoding="utf-8") == "mine"  # left alone
    assert (out / "package.xml").is_file() and (out / "urdf" / f"{DEFAULT_NAME}.urdf").is_file()
    # forcing again replaces the package's files with the new options
    assert run(["ros-package", str(out), "--force", "--mass-model", "adams"], capsys)[0] == 0
    assert "mass_model=adams" in (out / "urdf" / f"{DEFAULT_NAME}.urdf").read_text(encoding="utf-8")


def test_an_empty_outdir_is_used_and_bad_outdirs_fail_in_one_line(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert run(["ros-package", str(empty)], capsys)[0] == 0 and (empty / "package.xml").is_file()
    afile = tmp_path / "file"
    afile.write_text("x", encoding="utf-8")
    for argv, words in (([str(afile)], "not a directory"), ([str(tmp_path / "new"), "--name", "Bad"], "REP 144"),
                        ([str(tmp_path / "new2"), "--mass-model", "heavy"], "invalid choice")):
        code, stdout, err = run(["ros-package", *argv], capsys)
        assert code == 2 and stdout == "" and err.count("\n") == 1 and words in err, err
    assert not (tmp_path / "new").exists() and not (tmp_path / "new2").exists()
    assert afile.read_text(encoding="utf-8") == "x"


def test_a_written_package_is_said_in_one_line(tmp_path, capsys):
    """Success prints one line naming the directory and every file written (those on disk), and how to build it."""
    out = tmp_path / "pkg"
    assert main(["ros-package", str(out)]) == 0
    stdout, err = capsys.readouterr()
    assert err == "" and stdout.count("\n") == 1 and stdout.startswith(f"wrote {out}: the ROS 2 package ")
    written = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    assert f"{len(written)} files ({', '.join(written)})" in stdout
