"""The Tables 1-2 line printed by ``dual-grasp plan``: fixed columns whatever the motion's name."""

from __future__ import annotations

import pytest

from dual_grasp.analysis.tables import LABEL_WIDTHS, TABLE_HEADER, PlanSummary, cell, table_row


def _summary(motion: str) -> PlanSummary:
    return PlanSummary(motion=motion, fp_mode="variable", friction_model="limit_surface", rd_max=0.54,
                       rdd_max=3.86, omega_max=0.99, omegad_max=7.02, t_e=4.29, fp_0=31.1, fp_max=31.3,
                       fp_med=30.8, t_lb=3.88)  # fmt: skip


def _columns(line: str) -> list[str]:
    """The text columns (by the header's widths) and the rest of a line."""
    out, at = [], 0
    for w in LABEL_WIDTHS:
        out.append(line[at : at + w])
        at += w
    return out + [line[at:]]


@pytest.mark.parametrize("motion", ["6d1", "hidden_h1", "my_long_custom_path_name"])
def test_row_keeps_the_header_columns_for_any_motion_name(motion):
    row, head = table_row(_summary(motion)), TABLE_HEADER
    assert len(row) == len(head)
    name, mode, friction, figures = _columns(row)
    assert name.endswith(" ") and mode.startswith("variable") and friction.startswith("limit_surface")
    assert name.rstrip() == motion or (name.rstrip().endswith("…") and motion.startswith(name.rstrip()[:-1]))
    # every figure right-aligned under its header word
    assert figures.split() == ["0.54", "3.86", "0.99", "7.02", "4.29", "31.1", "31.3", "30.8", "3.88", "1.106"]
    ends = [i + len(w) for i, w in _words(_columns(head)[3])]
    assert ends == [i + len(w) for i, w in _words(figures)]


def _words(text: str) -> list[tuple[int, str]]:
    """(start, word) of each whitespace-separated word."""
    out, i = [], 0
    for w in text.split():
        i = text.index(w, i)
        out.append((i, w))
        i += len(w)
    return out


def test_the_old_run_on_is_gone():
    """A 9-character name used to run into the mode column ("hidden_h1variable")."""
    row = table_row(_summary("hidden_h1"))
    assert "hidden_h1variable" not in row and "hidden_h1 " in row


def test_cell_cuts_long_names_with_an_ellipsis_and_a_space():
    assert cell("abc", 6) == "abc   "
    assert cell("abcdef", 6) == "abcd… "
    assert cell("abcde", 6) == "abcde "
