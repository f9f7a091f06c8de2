"""The exception tree holds only errors that are raised: a class nobody raises is a promise not kept."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import uwbnav.errors as errors

SRC = Path(__file__).resolve().parents[1] / "src" / "uwbnav"


def _raised_names() -> set[str]:
    names: set[str] = set()
    for path in SRC.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Raise) and node.exc is not None:
                exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
                if isinstance(exc, ast.Name):
                    names.add(exc.id)
                elif isinstance(exc, ast.Attribute):
                    names.add(exc.attr)
    return names


def test_every_error_class_is_raised_or_is_the_base_of_one_that_is():
    classes = {
        n: c for n, c in inspect.getmembers(errors, inspect.isclass) if issubclass(c, errors.UwbnavError)
    }
    raised = {n for n in _raised_names() if n in classes}
    used = {b.__name__ for n in raised for b in classes[n].__mro__ if b.__name__ in classes}
    assert sorted(set(classes) - used) == []


def test_every_error_also_inherits_the_matching_builtin_one():
    for name, cls in inspect.getmembers(errors, inspect.isclass):
        if issubclass(cls, errors.UwbnavError) and cls is not errors.UwbnavError:
            builtins = [
                b
                for b in cls.__mro__
                if b.__module__ == "builtins" and b not in (Exception, BaseException, object)
            ]
            assert builtins, name
