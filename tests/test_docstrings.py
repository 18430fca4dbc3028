"""Docs people learn from (#25 item 6, python-control's docstring test as the model): every
public name of the library's packages has a numpydoc docstring with the sections it needs
(``Parameters`` or ``Attributes``, ``Returns`` for a function, ``Examples``), and every
example in them runs (doctest)."""

from __future__ import annotations

import doctest
import importlib
import inspect
import re

import pytest

PACKAGES = (
    "prolong.systems",
    "prolong.prognostics",
    "prolong.control",
    "prolong.supervision",
    "prolong.simulation",
    "prolong.analysis",
    "prolong.plants",
    "prolong.codegen",
)
_SECTION = re.compile(
    r"^\s*(Parameters|Returns|Yields|Raises|Examples|Attributes)\s*\n\s*-{3,}", re.M
)


def _public() -> list[tuple[str, object]]:
    out = []
    for pkg in PACKAGES:
        module = importlib.import_module(pkg)
        for name in module.__all__:
            obj = getattr(module, name)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                out.append((f"{pkg}.{name}", obj))
    return out


def _fields(cls: type) -> bool:
    """Whether a class has anything to describe: fields, members or constructor arguments
    (a protocol or a marker class has none)."""
    if getattr(cls, "_is_protocol", False):
        return False
    if getattr(cls, "__dataclass_fields__", None) or getattr(cls, "__members__", None):
        return True
    init = cls.__dict__.get("__init__")
    return init is not None and len(inspect.signature(init).parameters) > 1


def _missing(obj: object) -> list[str]:
    """The sections ``obj``'s docstring lacks."""
    found = set(_SECTION.findall(inspect.getdoc(obj) or ""))
    need = ["Examples"]
    if inspect.isfunction(obj):
        if inspect.signature(obj).parameters:
            need.append("Parameters")
        need.append("Returns")
    elif isinstance(obj, type) and _fields(obj):
        need.append("Attributes")
    alternatives = {"Returns": {"Returns", "Yields"}, "Attributes": {"Attributes", "Parameters"}}
    return [s for s in need if not found & alternatives.get(s, {s})]


def test_every_public_name_has_its_numpydoc_sections():
    names = _public()
    assert len(names) > 100
    missing = {name: need for name, obj in names if (need := _missing(obj))}
    assert missing == {}, missing


# the plants' scenario declarations too (plain data the application reads)
MODULES = sorted(
    {inspect.getmodule(obj).__name__ for _, obj in _public()} | {"prolong.plants.ema_scenario"}
)


@pytest.mark.parametrize("module", MODULES)
def test_the_examples_in_the_docstrings_run(module):
    flags = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
    result = doctest.testmod(importlib.import_module(module), optionflags=flags)
    assert result.failed == 0, result
