"""The payment export: one row per annotator who judged the study, with what paying them needs."""
from __future__ import annotations

import csv
import io
import json

import pytest

from evalapp.arena.payments import PAYMENT_COLUMNS, PaymentFormatError, export_annotators, payment_records
from evalapp.arena.studies import NoStudy
from evalapp.store.annotators import set_excluded


def test_one_row_per_annotator_who_judged_with_the_counted_judgments(pool):
    pool.judge(pool.annotator("ann"), 3, lambda left, right: "left")
    cheat = pool.annotator("cheat")
    pool.judge(cheat, 2, lambda left, right: "right")
    pool.annotator("idle")  # judged nothing: not paid, not listed
    set_excluded(pool.db, cheat, True)
    rows = {r["annotator"]: r for r in payment_records(pool.db, "default")}
    assert set(rows) == {"ann", "cheat"}
    assert (rows["ann"]["judgments"], rows["ann"]["counted_judgments"], rows["ann"]["excluded"]) == (3, 3, False)
    assert (rows["cheat"]["judgments"], rows["cheat"]["counted_judgments"], rows["cheat"]["excluded"]) == (2, 0, True)
    assert rows["ann"]["watch_rule"] == "no rule" and rows["ann"]["completion_code"] == ""
    assert all(list(r) == PAYMENT_COLUMNS for r in rows.values())


def test_the_export_formats_and_errors(pool):
    pool.judge(pool.annotator("ann"), 1, lambda left, right: "left")
    table = list(csv.reader(io.StringIO(export_annotators(pool.db, "default"))))
    assert table[0] == PAYMENT_COLUMNS and len(table) == 2 and table[1][1] == "ann"
    assert json.loads(export_annotators(pool.db, "default", "json"))[0]["judgments"] == 1
    with pytest.raises(PaymentFormatError, match="unknown export format 'xml'; choose csv or json"):
        export_annotators(pool.db, "default", "xml")
    with pytest.raises(NoStudy, match="Did you mean 'default'"):
        payment_records(pool.db, "defaults")
