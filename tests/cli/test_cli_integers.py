"""Every integer option of every `evalapp` command (enumerated from the click group, the lazily loaded commands
and the nested groups included) takes ASCII digits only, through the one param type cli.params.WholeNumber (click's
INT and IntRange call int(), which reads "٣" as 3 and "1_0" as 10)."""
from __future__ import annotations

import click
import pytest
from click.testing import CliRunner

from evalapp.cli import main
from evalapp.cli.params import WholeNumber
from evalapp.names import MAX_ID
from tests.helpers.cli import commands


def _integer_options():
    out = []
    for path, cmd in commands(main):
        for p in cmd.params:
            if isinstance(p.type, (WholeNumber, click.types.IntParamType)):
                out.append((path, p))
    return out


INTEGER_OPTIONS = _integer_options()


def test_every_integer_option_is_a_whole_number():
    assert len(INTEGER_OPTIONS) >= 30  # rollout, dataset, ratings, simulate, sim, serve, up, leaderboard, ...
    plain = [f"evalapp {' '.join(path)} {p.opts[0]}: {p.type!r}" for path, p in INTEGER_OPTIONS
             if not isinstance(p.type, WholeNumber)]
    assert not plain, "integer options on click's int(): " + ", ".join(plain)


@pytest.mark.parametrize("path,param", INTEGER_OPTIONS, ids=[f"{' '.join(c)}:{p.name}" for c, p in INTEGER_OPTIONS])
@pytest.mark.parametrize("raw", ["٣", "²", "𝟗", "1_0", "-1", "1e3", "99999999999999999999999", str(MAX_ID + 1)])
def test_integer_options_refuse_what_is_not_ascii_digits(path, param, raw):
    result = CliRunner().invoke(main, [*path, param.opts[0], raw])
    assert result.exit_code == 2, result.output
    assert f"Invalid value for '{param.opts[0]}'" in result.output and "Traceback" not in result.output
    assert ("0-9" in result.output) or ("between" in result.output), result.output


@pytest.mark.parametrize("path,param", INTEGER_OPTIONS, ids=[f"{' '.join(c)}:{p.name}" for c, p in INTEGER_OPTIONS])
def test_integer_options_take_their_bounds(path, param):
    t = param.type
    assert t.convert(str(t.lo), param, None) == t.lo and t.convert(f" {t.hi} ", param, None) == t.hi
    with pytest.raises(click.BadParameter, match="between"):
        t.convert(str(t.hi + 1), param, None)
    if t.lo > 0:
        with pytest.raises(click.BadParameter, match="between"):
            t.convert(str(t.lo - 1), param, None)
