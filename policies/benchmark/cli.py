"""Command lines derived from configuration dataclasses: every field a flag, with its default
and its documentation, so that a script cannot drift from its config.

``add_config_arguments(parser, RunConfig)`` adds ``--n-envs`` for ``RunConfig.n_envs``: its type
from the annotation (``int``, ``float``, ``str``, ``X | None`` with ``none`` for None,
``bool`` as ``--flag`` / ``--no-flag``), its default from the dataclass, its help from the
field's documentation (an attribute docstring under the field, or its entry in the class's
``Attributes:`` section). ``config_from_arguments(RunConfig, args)`` builds the config back.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import re
import textwrap
import types
import typing
from collections.abc import Iterable
from typing import Any, TypeVar

__all__ = ["add_config_arguments", "config_from_arguments", "field_docs", "flag_of"]

T = TypeVar("T")


def flag_of(name: str, prefix: str = "") -> str:
    """The flag of a field: ``n_envs`` -> ``--n-envs`` (``prefix`` goes before the name)."""
    return "--" + (prefix + name).replace("_", "-")


def field_docs(cls: type) -> dict[str, str]:
    """Each field's documentation: attribute docstrings first, else the ``Attributes:``
    entries of the class docstring (``a, b: text`` documents both); a base class's documents
    the fields it defines, a subclass's win."""
    docs: dict[str, str] = {}
    for base in reversed(cls.__mro__[1:]):
        if dataclasses.is_dataclass(base):
            docs.update({k: v for k, v in _own_field_docs(base).items() if v})
    docs.update({k: v for k, v in _own_field_docs(cls).items() if v or k not in docs})
    return docs


def _own_field_docs(cls: type) -> dict[str, str]:
    """The documentation one class's own source gives its fields."""
    docs: dict[str, str] = {}
    text = inspect.getdoc(cls) or ""
    section = re.search(r"^Attributes:\n(?P<body>(?:[ \t]+.*\n?|\n)*)", text, flags=re.M)
    if section:
        entry: list[str] | None = None
        names: list[str] = []
        for line in textwrap.dedent(section["body"]).splitlines():
            head = re.match(r"^([a-z_][\w, ]*):\s*(.*)$", line)
            if head and not line.startswith(" "):
                names = [n.strip() for n in head[1].split(",")]
                entry = [head[2]]
                for name in names:
                    docs[name] = ""
            elif entry is not None and line.strip():
                entry.append(line.strip())
            for name in names:
                docs[name] = " ".join(entry or [])
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    except (OSError, TypeError):
        return docs
    body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
    for node, after in zip(body, body[1:], strict=False):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(after, ast.Expr)
            and isinstance(after.value, ast.Constant)
            and isinstance(after.value.value, str)
        ):
            docs[node.target.id] = " ".join(after.value.value.split())
    return docs


def _parser_of(annotation: Any) -> tuple[Any, bool]:
    """(the argparse type of an annotation, whether None is allowed)."""
    args = typing.get_args(annotation)
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        optional = type(None) in args
        concrete = [a for a in args if a is not type(None)]
        # a union of a plain type and something a command line cannot give (a tool list):
        # the plain type
        simple = [a for a in concrete if a in (int, float, str)]
        if not simple:
            raise TypeError(f"no command-line type for {annotation!r}")
        return simple[0], optional
    if annotation in (int, float, str, bool):
        return annotation, False
    if origin is tuple and args == (str, Ellipsis):  # names: one or more words
        return tuple, False
    raise TypeError(f"no command-line type for {annotation!r}")


def add_config_arguments(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    cls: type,
    prefix: str = "",
    exclude: Iterable[str] = (),
    choices: dict[str, Iterable[str]] | None = None,
) -> None:
    """A flag for every field of dataclass ``cls`` but those in ``exclude``."""
    hints = typing.get_type_hints(cls)
    docs = field_docs(cls)
    choices = choices or {}
    skipped = set(exclude)
    for f in dataclasses.fields(cls):
        if f.name in skipped or not f.init:
            continue
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            raise TypeError(f"{cls.__name__}.{f.name} has no default to show as a flag's")
        kind, optional = _parser_of(hints[f.name])
        doc = docs.get(f.name, "") or f"{cls.__name__}.{f.name}"
        flag = flag_of(f.name, prefix)
        if kind is bool:
            parser.add_argument(
                flag,
                dest=prefix + f.name,
                action=argparse.BooleanOptionalAction,
                default=default,
                help=f"{doc} (default: {default})",
            )
            continue
        if kind is tuple:
            parser.add_argument(
                flag,
                dest=prefix + f.name,
                nargs="+",
                default=default,
                choices=list(choices[f.name]) if f.name in choices else None,
                help=f"{doc} (default: {' '.join(default)})".replace("%", "%%"),
            )
            continue

        def convert(text: str, kind: Any = kind, optional: bool = optional) -> Any:
            return None if optional and text.lower() == "none" else kind(text)

        convert.__name__ = kind.__name__  # argparse names the type in its errors
        shown = "none" if default is None else default
        parser.add_argument(
            flag,
            dest=prefix + f.name,
            type=convert,
            default=default,
            choices=(list(choices[f.name]) + [None] * optional) if f.name in choices else None,
            help=f"{doc} (default: {shown})".replace("%", "%%"),
        )


def config_from_arguments(
    cls: type[T], args: argparse.Namespace, prefix: str = "", **overrides: Any
) -> T:
    """The ``cls`` instance of the parsed flags (fields without a flag keep their default;
    ``overrides`` win)."""
    values = {
        f.name: getattr(args, prefix + f.name)
        for f in dataclasses.fields(cls)  # type: ignore[arg-type]
        if hasattr(args, prefix + f.name)
    }
    values.update(overrides)
    return cls(**values)
