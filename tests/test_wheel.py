"""The package works installed, not only from its checkout: build the wheel once, install it into
a fresh virtualenv, and run the commands from a directory outside the repository.

The fresh venv gets the dependencies through a ``.pth`` line naming this interpreter's
site-packages (a plain path line: the ``__editable__`` finder of the checkout's own install,
also there, is not run), so nothing heavy is installed and the wheel's ``arc_editor`` is the one
imported — checked, since a test that ran the checkout's copy would prove nothing. The real data
is hidden (``$ARC_EDITOR_DATA`` unset): none of these commands may need it.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import urllib.request
import zipfile
from dataclasses import dataclass
from pathlib import Path

import pytest
from browser import free_port, run_server
from snapshot_compare import differences

from arc_editor.paths import DATA_ENV, SOURCE_CHECKOUT

pytestmark = pytest.mark.slow

GOLDEN = Path(__file__).parent / "golden" / "default_scene.json"
SHIPPED = ("scenes", "constraints")
COPY_IGNORE = shutil.ignore_patterns(
    ".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", ".*_cache", "results"
)


@dataclass(frozen=True)
class Installed:
    wheel: Path
    venv: Path
    workdir: Path
    """An empty directory outside the repository, the commands' working directory."""
    env: dict[str, str]

    @property
    def python(self) -> Path:
        return self.venv / "bin" / "python"

    def run(self, *args: str, timeout: float = 300.0) -> subprocess.CompletedProcess[str]:
        command = [str(self.venv / "bin" / "arc-editor"), *args]
        return subprocess.run(
            command,
            cwd=self.workdir,
            env=self.env,
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )


def _checked(command: list[str]) -> None:
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    assert done.returncode == 0, f"{command} failed:\n{done.stdout}\n{done.stderr}"


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Installed:
    """One wheel built from a clean copy of the checkout (no stale ``build/``), one venv."""
    if SOURCE_CHECKOUT is None:
        pytest.skip("not running from a source checkout: there is no repository to build")
    root = tmp_path_factory.mktemp("wheel")
    source, dist, venv, workdir = root / "src", root / "dist", root / "venv", root / "work"
    shutil.copytree(SOURCE_CHECKOUT, source, ignore=COPY_IGNORE)
    # build isolation fetches setuptools>=77 from the configured (local, offline) index
    pip = [sys.executable, "-m", "pip"]
    _checked([*pip, "wheel", "--no-deps", "-q", "-w", str(dist), str(source)])
    (wheel,) = dist.glob("arc_editor-*.whl")
    _checked([sys.executable, "-m", "venv", "--without-pip", str(venv)])
    site = Path(sysconfig.get_path("purelib", vars={"base": str(venv), "platbase": str(venv)}))
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (site / "arc_editor_test_deps.pth").write_text("".join(f"{p}\n" for p in sorted(deps)))
    python = str(venv / "bin" / "python")
    _checked([*pip, "--python", python, "install", "-q", "--no-deps", "--no-index", str(wheel)])
    workdir.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", DATA_ENV)}
    return Installed(wheel, venv, workdir, env)


def test_the_wheel_ships_every_module_scene_constraint_set_and_demonstration(
    installed: Installed,
) -> None:
    assert SOURCE_CHECKOUT is not None
    names = set(zipfile.ZipFile(installed.wheel).namelist())
    for tree in SHIPPED:
        files = [
            p
            for p in (SOURCE_CHECKOUT / tree).rglob("*")
            if p.is_file() and not p.name.startswith(".")  # "**/*" leaves out .gitkeep & co
        ]
        expected = {
            f"arc_editor/resources/{p.relative_to(SOURCE_CHECKOUT).as_posix()}" for p in files
        }
        assert expected, tree
        assert not expected - names, f"{tree}/ files missing from the wheel"
    assert "arc_editor/resources/scenes/pouring_demos/scripted_pour_01.json" in names
    assert "arc_editor/resources/scenes/tong/mailbox.json" in names
    assert "arc_editor/resources/constraints/pouring_builtin.json" in names
    package = SOURCE_CHECKOUT / "arc_editor"
    modules = {
        p.relative_to(SOURCE_CHECKOUT).as_posix()
        for p in package.rglob("*.py")
        if "__pycache__" not in p.parts
    }
    assert not modules - names, "modules missing from the wheel (setup.py's package list)"


def test_the_installed_copy_is_what_imports(installed: Installed) -> None:
    probe = (
        "import json, arc_editor, arc_editor.paths as p; print(json.dumps([arc_editor.__file__, "
        "str(p.SCENES_DIR), str(p.CONSTRAINTS_DIR), p.SOURCE_CHECKOUT is None]))"
    )
    done = subprocess.run(
        [str(installed.python), "-c", probe],
        cwd=installed.workdir,
        env=installed.env,
        capture_output=True,
        text=True,
        check=True,
    )
    module, scenes, constraints, no_checkout = json.loads(done.stdout)
    venv = installed.venv.resolve()
    for path in (module, scenes, constraints):
        assert Path(path).resolve().is_relative_to(venv), path
    assert Path(scenes, "pouring.json").is_file()
    assert no_checkout


def test_snapshot_from_another_directory_matches_the_golden_default_scene(
    installed: Installed,
) -> None:
    done = installed.run("snapshot", "--frame", "40", "--out", "x.json")
    assert done.returncode == 0, done.stderr
    actual = json.loads((installed.workdir / "x.json").read_text())
    problems = differences(json.loads(GOLDEN.read_text()), actual)
    assert not problems, "\n".join(problems[:20])
    names = {n["name"] for n in actual["nodes"]}  # the whole default: demos, skill, the ring
    assert sum(n.startswith("/demos/") for n in names) == 8
    assert {"/skill/ghosts", "/skill/path", "/scene/obstacles/ring"} <= names


def test_a_scene_given_by_path_gets_its_builtin_demos_and_skill(installed: Installed) -> None:
    """A copy of the shipped pouring scene (named ``pouring``) is the built-in task."""
    copy = installed.workdir / "my_pouring.json"
    assert SOURCE_CHECKOUT is not None
    shutil.copyfile(SOURCE_CHECKOUT / "scenes" / "pouring.json", copy)
    # the scene's mesh obstacle (the ring) is a file relative to it: a copy takes its meshes along
    shutil.copytree(SOURCE_CHECKOUT / "scenes" / "meshes", installed.workdir / "meshes")
    done = installed.run("snapshot", "--scene", str(copy), "--frame", "40", "--out", "y.json")
    assert done.returncode == 0, done.stderr
    actual = json.loads((installed.workdir / "y.json").read_text())
    expected = json.loads(GOLDEN.read_text())
    assert [n["name"] for n in actual["nodes"]] == [n["name"] for n in expected["nodes"]]


def test_serve_from_another_directory_serves_its_page(
    installed: Installed, monkeypatch: pytest.MonkeyPatch
) -> None:
    for name in list(os.environ):
        if name not in installed.env:
            monkeypatch.delenv(name)
    monkeypatch.chdir(installed.workdir)
    command = [str(installed.venv / "bin" / "arc-editor"), "serve", "--port", str(free_port())]
    with (
        run_server(command, timeout=120.0) as (url, _process),
        urllib.request.urlopen(url, timeout=30) as response,
    ):
        assert response.status == 200
        page = response.read().decode("utf-8", "replace")
    assert "<html" in page.lower()


def test_teleop_follows_the_shipped_tong_path_headless(installed: Installed) -> None:
    done = installed.run("teleop", "--scene", "mailbox", "--assist", "--json")
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["scene"] == "mailbox"
    assert Path(summary["tong"]).resolve().is_relative_to(installed.venv.resolve())
    assert summary["frames"] > 100
    assert summary["compliance_percent"]["horizontal"] > 90.0  # README: 99.0 % with assist


def test_plan_without_a_skill_plans_the_builtin_pouring_skill(installed: Installed) -> None:
    done = installed.run("plan", "--seed", "0", "--json")
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["skill"] == "built-in pouring"
    assert result["success"] is True
    assert len(result["segments"]) == 6


def test_bench_repair_without_data_names_both_fixes(installed: Installed) -> None:
    done = installed.run("bench", "repair", "--trials", "1")
    assert done.returncode == 1
    assert "--data DIR" in done.stderr and f"${DATA_ENV}" in done.stderr
    assert "Traceback" not in done.stderr
