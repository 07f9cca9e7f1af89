"""Pages of a long admin list: which page was asked for (``?page=N``, 1-based), and the numbers the shared pager
(``templates/admin/_pagination.html``) shows. Why every admin list is cut into pages: with 10,000 annotators the
annotators page was 22 MiB of HTML and took seconds to render; a page of rows costs the same at any size."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence, TypeVar

from flask import request

from ..names import MAX_ID, whole_number

T = TypeVar("T")


@dataclass(frozen=True)
class Page:
    """Page ``number`` of ``pages`` (``per_page`` rows each) of ``total`` rows; ``arg`` is its query parameter."""

    number: int
    per_page: int
    total: int
    arg: str = "page"

    @property
    def pages(self) -> int:
        return max(1, -(-self.total // self.per_page))

    @property
    def offset(self) -> int:
        return (self.number - 1) * self.per_page

    def of(self, rows: Sequence[T]) -> list[T]:
        """This page's rows of all ``rows``."""
        return list(rows[self.offset:self.offset + self.per_page])


def page_arg(total: int, per_page: int, arg: str = "page") -> Page:
    """The page ``?<arg>=`` of a GET asks for (1 when absent; past the last: shown empty, not an error). A POST that
    answers with a list shows its first page: its form sends no page, and a query string it never sends must not
    turn a change already stored into a 400."""
    raw = request.args.get(arg) if request.method == "GET" else None
    number = whole_number(raw or "1", arg, lo=1, hi=MAX_ID)
    return Page(number, max(1, per_page), total, arg)
