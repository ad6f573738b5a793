"""Check a built wheel: it holds every file pathctl needs at run time (every module of every
subpackage, the shipped URDFs and meshes, the scenarios and their data files, the HTML templates,
py.typed) and the license.

Usage: python scripts/check_wheel.py dist/pathctl-*.whl
"""

from __future__ import annotations

import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: (folder in the source tree, where it lands in the wheel)
SHIPPED = (
    ("robots", "pathctl/robots"),
    ("pathctl/app/scenarios", "pathctl/app/scenarios"),
    ("pathctl/app/templates", "pathctl/app/templates"),
)


def expected() -> set[str]:
    names = {"pathctl/py.typed"}
    for path in (ROOT / "pathctl").rglob("*.py"):  # a subpackage left out of pyproject's list
        if "__pycache__" not in path.parts:
            names.add(path.relative_to(ROOT).as_posix())
    for folder, target in SHIPPED:
        for path in (ROOT / folder).rglob("*"):
            if path.is_file() and "__pycache__" not in path.parts:
                names.add(f"{target}/{path.relative_to(ROOT / folder).as_posix()}")
    return names


def main(wheel: str) -> int:
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = sorted(expected() - names)
    licensed = any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    if missing or not licensed:
        for name in missing:
            print(f"check_wheel: {wheel} lacks {name}", file=sys.stderr)
        if not licensed:
            print(f"check_wheel: {wheel} has no LICENSE in its metadata", file=sys.stderr)
        return 1
    print(f"check_wheel: {Path(wheel).name} holds all {len(expected())} shipped files and LICENSE")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1]))
