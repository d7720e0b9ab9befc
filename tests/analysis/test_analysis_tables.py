"""The result tables depend on the test conditions only: no import of the protocol (no import circle)."""

import subprocess
import sys

from legged_gait.analysis.conditions import EvalSettings, table_columns
from legged_gait.analysis.tables import ablation_rows, fidelity_rows


def test_tables_import_no_protocol():
    code = (
        "import sys, legged_gait.analysis.tables as t, legged_gait.analysis.conditions as c; "
        "assert 'legged_gait.analysis.protocol' not in sys.modules, 'tables imported the protocol'; "
        "assert 'torch' not in sys.modules, 'tables / conditions pulled in torch'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_rows_in_the_papers_order_without_results():
    s = EvalSettings.quick()
    results = {"columns": [c.name for c in table_columns(False)], "cells": [], "fidelity": []}
    rows = ablation_rows(results, s)
    assert [r[1] for r in rows] == ["Normal flat"] * 4 + ["Rough flat"] * 4 + ["Stairs"] * 4 + ["Slopes"] * 4
    assert rows[0][2] == "v_x^cmd = 1 m/s" and rows[-1][2] == "theta_slope = 40 deg"
    assert all(cell == "N/A" for r in rows for cell in r[3]) and len(rows[0][3]) == 6
    assert fidelity_rows(results) == []
