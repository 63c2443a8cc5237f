"""A method's options: one frozen dataclass per method, parsed and checked in one place.

A subclass of :class:`Options` declares each option once, with its default, what it accepts
(:mod:`mrta_opt.core.validate`) and one line of help::

    @dataclass(frozen=True)
    class GAOptions(Options):
        population: int = option(60, Whole(2), "chromosomes per generation")

:meth:`Options.parse` is the one way options get in, from Python keywords or the command line's
``--option KEY=VALUE``: an unknown key is refused with the list of known ones, a bad value with
the constraint's phrase, and ``--help`` lists the same fields with their defaults.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

from mrta_opt.core.errors import InputError
from mrta_opt.core.validate import Anything, Constraint

__all__ = ["NoOptions", "Options", "option"]

O = TypeVar("O", bound="Options")  # noqa: E741


def option(default: Any, check: Constraint | None = None, help: str = "") -> Any:
    """A field of an :class:`Options` class: its default, what it accepts, one line of help."""
    return dataclasses.field(default=default,
                             metadata={"check": check or Anything(), "help": help})


@dataclass(frozen=True)
class Options:
    """Base of every method's options; a subclass is a frozen dataclass of :func:`option` fields.

    Every field is checked when an instance is made, so an ``Options`` value is always valid.
    """

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            check = f.metadata.get("check")
            if check is not None:
                value = check.check(f.name, getattr(self, f.name))
                object.__setattr__(self, f.name, value)

    @classmethod
    def parse(cls: type[O], method: str, values: Mapping[str, Any]) -> O:
        """The options ``values`` (keywords, or ``--option`` pairs) for ``method``, checked.

        Raises
        ------
        InputError
            Naming the first unknown key with the known ones, or the first bad value.
        """
        known = [f.name for f in dataclasses.fields(cls)]
        for key in values:
            if key not in known:
                expected = f"one of {known}" if known else "none: it takes no options"
                raise InputError("option", f"{key!r} is not an option of {method}; expected "
                                           f"{expected}")
        return cls(**dict(values))

    def given(self) -> dict[str, Any]:
        """The options that differ from their defaults, by name."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if getattr(self, f.name) is not f.default and getattr(self, f.name) != f.default}

    @classmethod
    def describe(cls) -> list[tuple[str, Any, str, str]]:
        """``(name, default, accepts, help)`` per option, for ``--help`` and the docs."""
        return [(f.name, f.default, f.metadata.get("check", Anything()).describe(),
                 f.metadata.get("help", "")) for f in dataclasses.fields(cls)]


@dataclass(frozen=True)
class NoOptions(Options):
    """For a method that takes no options: any option given is refused."""
