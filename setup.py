"""Packaging that ``pyproject.toml`` cannot say: the shipped ``scenes/`` and ``constraints/`` trees.

They stay at the top of the repository and go into the wheel as the resource packages
``arc_editor.resources.scenes`` / ``.constraints`` (read by :mod:`arc_editor.paths`). A
``package-dir`` mapping needs those packages named in ``packages``, which pyproject's
``packages.find`` cannot add to; here the package list is still found, so a new sub-package of
``arc_editor`` ships without editing this file. Every file under the two trees ships, whatever its
extension (scene JSON, demonstrations, tong paths, mesh files); their sub-directories with
importable names (``tong``, ``pouring_demos``) are listed as packages too, as setuptools asks of
data directories Python could import.
"""

from pathlib import Path

from setuptools import find_packages, setup

HERE = Path(__file__).parent
RESOURCES = {
    "arc_editor.resources.scenes": "scenes",
    "arc_editor.resources.constraints": "constraints",
}


def data_packages(package: str, directory: str) -> list[str]:
    """``package`` and one package per sub-directory of ``directory`` with importable names."""
    found = [package]
    for sub in sorted((HERE / directory).rglob("*")):
        parts = sub.relative_to(HERE / directory).parts
        if sub.is_dir() and all(part.isidentifier() for part in parts):
            found.append(".".join((package, *parts)))
    return found


setup(
    packages=[
        *find_packages(include=["arc_editor", "arc_editor.*"]),
        *(name for package, path in RESOURCES.items() for name in data_packages(package, path)),
    ],
    package_dir=RESOURCES,
    package_data={package: ["**/*"] for package in RESOURCES},
)
