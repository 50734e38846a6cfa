"""constraints/: CI's two pin sets match pyproject.toml's dependency ranges.

``constraints/ci.txt`` pins today's versions, ``constraints/lower-bounds.txt`` every dependency
that pyproject.toml names at the lowest version its range allows; both come from
``constraints/compile.sh``. A range whose lower bound cannot be installed any more (no wheel for
Python 3.11, a build against an older numpy ABI) shows up here as a pin above the bound.
"""

from __future__ import annotations

import tomllib

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

from .conftest import REPO

#: The extras that CI installs (``.ci/run``), beside the core dependencies.
CI_EXTRAS = ("test", "robots", "docs", "sim")


def _declared() -> list[Requirement]:
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    reqs = list(project["dependencies"])
    for extra in CI_EXTRAS:
        reqs += project["optional-dependencies"][extra]
    return [Requirement(r) for r in reqs]


def _pins(name: str) -> dict[str, Version]:
    pins = {}
    for line in (REPO / "constraints" / name).read_text().splitlines():
        line = line.split("#")[0].strip()
        if line:
            pkg, _, version = line.partition("==")
            pins[canonicalize_name(pkg.split("[")[0])] = Version(version.split(";")[0].strip())
    return pins


def _lower_bound(req: Requirement) -> Version:
    (low,) = [Version(s.version) for s in req.specifier if s.operator == ">="]
    return low


def _applies(req: Requirement) -> bool:
    """CI's platform (x86-64 Linux, CPython 3.11) is the one the files are compiled for."""
    env = {"platform_machine": "x86_64", "sys_platform": "linux", "python_version": "3.11"}
    return req.marker is None or req.marker.evaluate(env)


@pytest.mark.parametrize("name", ["ci.txt", "lower-bounds.txt"])
def test_every_declared_dependency_is_pinned_inside_its_range(name):
    pins = _pins(name)
    for req in filter(_applies, _declared()):
        key = canonicalize_name(req.name)
        assert key in pins, f"{req} is not in constraints/{name}: run constraints/compile.sh"
        assert req.specifier.contains(pins[key], prereleases=True), (req, pins[key])


def test_every_declared_dependency_has_a_lower_bound():
    for req in _declared():
        assert any(s.operator == ">=" for s in req.specifier), f"{req}: give a lower bound"


def test_the_lower_bounds_file_tests_each_range_at_its_bound():
    """A pin above the bound means the bound is not what is tested: raise the bound to the pin.

    The pin may add release numbers to the bound (``>=4.8`` tested at ``4.8.0.76``, the first
    4.8 release there is), never go past its series.
    """
    pins = _pins("lower-bounds.txt")
    above = []
    for req in filter(_applies, _declared()):
        low, pin = _lower_bound(req), pins[canonicalize_name(req.name)]
        if pin.release[: len(low.release)] != low.release:
            above.append(f"{req}: tested at {pin}; raise the bound to >={pin}")
    assert not above, "\n".join(above)
