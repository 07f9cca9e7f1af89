"""A serving process's own settings (evalapp.cli.serving.tune_for_serving), checked in a fresh interpreter: they are
process-wide, and the test process must keep its own."""
import json
import subprocess
import sys

SCRIPT = """
import gc, json, sys
from evalapp import create_app
from evalapp.cli.serving import GIL_SWITCH_INTERVAL_S, tune_for_serving
app = create_app({"TESTING": True, "INSTANCE": sys.argv[1]})
before = {"frozen": gc.get_freeze_count(), "old": len(gc.get_objects(generation=2))}
tune_for_serving()
after = {"frozen": gc.get_freeze_count(), "old": len(gc.get_objects(generation=2))}
print(json.dumps({"before": before, "after": after, "switch": sys.getswitchinterval(), "want": GIL_SWITCH_INTERVAL_S}))
"""


def test_serving_process_freezes_what_start_up_made_and_switches_the_gil_often(tmp_path):
    out = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path / "instance")], capture_output=True, text=True,
                         check=True, timeout=120)
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["before"]["frozen"] == 0
    # the app's start-up objects (tens of thousands) are out of every future full collection's walk
    assert r["after"]["frozen"] > 10_000 and r["after"]["frozen"] >= r["before"]["old"]
    assert r["after"]["old"] < 100
    assert r["switch"] == r["want"] == 0.001
