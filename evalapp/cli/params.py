"""The click parameter types of every ``evalapp`` command: whole and decimal numbers written with ASCII digits only
(the rule of :mod:`evalapp.names`, which the web forms share) and ``KEY=VALUE`` settings."""
from __future__ import annotations

from typing import Optional

import click

from ..errors import InvalidInput
from ..names import MAX_ID, decimal_number, whole_number

__all__ = ["WholeNumber", "DecimalNumber", "KeyValue"]


class WholeNumber(click.ParamType):
    """Every integer option of the CLI: :func:`whole_number` in ``lo..hi``. Why not click's INT or IntRange: they
    call Python's int(), which takes "٣" and "²" as numbers (and "1_000", and digits from any script)."""

    name = "integer"

    def __init__(self, lo: int = 0, hi: int = MAX_ID) -> None:
        self.lo, self.hi = lo, hi

    def convert(self, value: object, param: Optional[click.Parameter], ctx: Optional[click.Context]) -> int:
        try:
            return whole_number(value, "the value", self.lo, self.hi)
        except InvalidInput as e:
            self.fail(str(e), param, ctx)

    def __repr__(self) -> str:
        return f"WholeNumber({self.lo}, {self.hi})"

    def get_metavar(self, param: click.Parameter, ctx: Optional[click.Context] = None) -> str:
        return f"{self.lo}..{self.hi}" if self.hi < MAX_ID else f"{self.lo}.."


class DecimalNumber(click.ParamType):
    """Every decimal option of the CLI: :func:`decimal_number` in ``lo..hi`` (``lo_open``: greater than ``lo``). Why
    not click's FLOAT or FloatRange: they call float(), which takes "٠.٥", "1e3", "nan" and "1_0"."""

    name = "number"

    def __init__(self, lo: float, hi: float, lo_open: bool = False) -> None:
        self.lo, self.hi, self.lo_open = lo, hi, lo_open

    def convert(self, value: object, param: Optional[click.Parameter], ctx: Optional[click.Context]) -> float:
        try:
            x = decimal_number(value, "the value", self.lo, self.hi)
        except InvalidInput as e:
            self.fail(str(e), param, ctx)
        if self.lo_open and x <= self.lo:
            self.fail(f"the value must be greater than {self.lo:g} (and at most {self.hi:g}), got {x:g}", param, ctx)
        return x

    def __repr__(self) -> str:
        return f"DecimalNumber({self.lo:g}, {self.hi:g}{', lo_open' if self.lo_open else ''})"

    def get_metavar(self, param: click.Parameter, ctx: Optional[click.Context] = None) -> str:
        return f"{self.lo:g}..{self.hi:g}"


class KeyValue(click.ParamType):
    """``KEY=VALUE`` -> (key, value), the value read as a TOML value (``64``, ``0.5``, ``true``, ``[32, 32]``,
    ``"64"``), as in an agent settings file; anything TOML cannot read stays the text it is (``name=fast``)."""

    name = "key=value"

    def convert(self, value: object, param: Optional[click.Parameter], ctx: Optional[click.Context]) -> tuple:
        if isinstance(value, tuple):
            return value
        key, sep, text = str(value).partition("=")
        if not sep or not key.strip():
            self.fail(f"expected KEY=VALUE, got {value!r}", param, ctx)
        import tomllib

        try:
            parsed = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            parsed = text
        return key.strip(), parsed
