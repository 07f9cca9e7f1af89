"""Every decimal option of every `evalapp` command (enumerated from the click group, the lazily loaded commands and
the nested groups included) takes ASCII digits and one point only, through the one param type cli.params.DecimalNumber
(click's FLOAT and FloatRange call float(), which reads "٠.٥" as 0.5, "1_0" as 10 and takes "nan")."""
from __future__ import annotations

import click
import pytest
from click.testing import CliRunner

from evalapp.cli import main
from evalapp.cli.params import DecimalNumber
from tests.helpers.cli import commands


def _decimal_options():
    return [(path, p) for path, cmd in commands(main) for p in cmd.params
            if isinstance(p.type, (DecimalNumber, click.types.FloatParamType))]


DECIMAL_OPTIONS = _decimal_options()
IDS = [f"{' '.join(c)}:{p.name}" for c, p in DECIMAL_OPTIONS]


def test_every_decimal_option_is_a_decimal_number():
    assert len(DECIMAL_OPTIONS) >= 13  # worker, agents add, simulate, study create/set
    plain = [f"evalapp {' '.join(path)} {p.opts[0]}: {p.type!r}" for path, p in DECIMAL_OPTIONS
             if not isinstance(p.type, DecimalNumber)]
    assert not plain, "decimal options on click's float(): " + ", ".join(plain)


@pytest.mark.parametrize("path,param", DECIMAL_OPTIONS, ids=IDS)
@pytest.mark.parametrize("raw", ["٠.٥", "½", "1_0", "-1", "1e3", "nan", "inf", "0x1", ". ", "1.2.3"])
def test_decimal_options_refuse_what_is_not_a_plain_decimal(path, param, raw):
    result = CliRunner().invoke(main, [*path, param.opts[0], raw])
    assert result.exit_code == 2, result.output
    assert f"Invalid value for '{param.opts[0]}'" in result.output and "Traceback" not in result.output


@pytest.mark.parametrize("path,param", DECIMAL_OPTIONS, ids=IDS)
def test_decimal_options_take_their_bounds_and_no_further(path, param):
    t = param.type
    assert t.convert(f" {t.hi:g} ", param, None) == t.hi and t.convert(t.hi, param, None) == t.hi
    with pytest.raises(click.BadParameter, match="between"):
        t.convert(f"{t.hi * 2 + 1:f}", param, None)
    if t.lo_open:
        with pytest.raises(click.BadParameter, match="greater than"):
            t.convert(f"{t.lo:f}", param, None)
        assert t.lo < t.convert(f"{(t.lo + t.hi) / 2:f}", param, None) < t.hi
    else:
        assert t.convert(f"{t.lo:f}", param, None) == t.lo


def test_a_decimal_written_plainly_is_read_exactly():
    t = DecimalNumber(0, 1)
    assert t.convert("0.25", None, None) == 0.25 and t.convert(".5", None, None) == 0.5 and \
        t.convert("1.", None, None) == 1.0


def test_evaluate_agents_lambdas_refuse_other_digits():
    result = CliRunner().invoke(main, ["evaluate-agents", "--lambdas", "0,٠.٥"])
    assert result.exit_code == 2 and "--lambdas" in result.output and "Traceback" not in result.output
    result = CliRunner().invoke(main, ["evaluate-agents", "--lambdas", "0,-1"])
    assert result.exit_code == 2 and "--lambdas" in result.output
