"""kbtool's lazy public façade: every public name resolves, and importing kbtool stays light."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

import kbtool


def test_all_is_sorted_and_names_every_lazy_name():
    assert kbtool.__all__ == sorted(kbtool.__all__)
    assert set(kbtool.__all__) == {"KbError", "__version__", *kbtool._LAZY}


@pytest.mark.parametrize("name", sorted(kbtool._LAZY))
def test_each_public_name_is_the_defining_modules_object(name):
    module = importlib.import_module(kbtool._LAZY[name])
    assert getattr(kbtool, name) is getattr(module, name)


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'plan_with_vision'"):
        kbtool.plan_with_vision  # noqa: B018


@pytest.mark.parametrize("module", ["kbtool", "kbtool.cli.app"])
def test_importing_the_package_or_the_cli_does_not_import_numpy(module):
    heavy = "('numpy', 'pinocchio', 'trimesh')"
    code = f"import sys, {module}; print(sorted(m for m in {heavy} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_version_has_one_source():
    from importlib.metadata import version

    from kbtool._version import __version__

    assert kbtool.__version__ == __version__ == version("kbtool")
