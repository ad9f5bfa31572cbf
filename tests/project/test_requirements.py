"""requirements.txt is the pinned, tested set of runtime dependencies: the same packages as
pyproject.toml's dependencies and [tune] extra, each pinned at a version its lower bound admits,
and the version this test run has installed."""

import importlib.metadata
import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
NAME = re.compile(r"^([A-Za-z0-9_.-]+)(\[[^\]]*\])?\s*(==|>=)\s*([^\s;#]+)")


def parse(lines, operator: str) -> dict[str, tuple[str, str]]:
    out = {}
    for line in lines:
        line = line.split("#")[0].strip()
        if not line:
            continue
        m = NAME.match(line)
        assert m and m[3] == operator, f"{line!r}: expected NAME{operator}VERSION"
        out[m[1].lower().replace("_", "-")] = (m[2] or "", m[4])
    return out


def version(text: str) -> tuple:
    return tuple(int(p) for p in re.findall(r"\d+", text))


def test_requirements_pin_what_pyproject_asks_for():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    wanted = parse([*project["dependencies"], *project["optional-dependencies"]["tune"]], ">=")
    pinned = parse((ROOT / "requirements.txt").read_text(encoding="utf-8").splitlines(), "==")
    assert pinned.keys() == wanted.keys()
    for name, (extras, pin) in pinned.items():
        assert extras == wanted[name][0], name
        assert version(pin) >= version(wanted[name][1]), f"{name}=={pin} is below pyproject's >={wanted[name][1]}"


def test_the_pinned_versions_are_the_ones_tested():
    pinned = parse((ROOT / "requirements.txt").read_text(encoding="utf-8").splitlines(), "==")
    installed = {name: importlib.metadata.version(name) for name in pinned}
    assert installed == {name: pin for name, (_, pin) in pinned.items()}


def test_every_subpackage_is_listed_for_the_wheel():
    # pyproject.toml lists the packages by hand (pages/ is mapped into the package, which find cannot do):
    # a new folder of modules that is not listed would be missing from the installed wheel
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "scaling_plane").rglob("__init__.py")}
    assert found | {"scaling_plane.pages"} == listed
