"""The pair grid's numbers: the Xavier's Carmel table, the paper's window and speed caps."""
import pytest

from pecc_ros1 import pair_grid


def test_carmel_table_matches_the_reference():
    table = pair_grid.XAVIER_CARMEL_FREQUENCIES_KHZ
    assert len(table) == 29 and table[0] == 115200 and table[-1] == 2265600
    assert all(b - a == 76800 for a, b in zip(table, table[1:]))
    assert table.index(1113600) == 13 and len(table[13:]) == 16     # the paper's 16 steps 1.11-2.26 GHz
    assert pair_grid.XAVIER_CARMEL_FREQUENCIES_HZ == tuple(khz * 1000.0 for khz in table)


def test_the_paper_grid_is_the_table_within_the_window():
    assert pair_grid.PAPER_F_HZ == tuple(khz * 1000.0 for khz in pair_grid.XAVIER_CARMEL_FREQUENCIES_KHZ[13:])
    assert pair_grid.PAPER_F_HZ[0] == 1113600000.0 and pair_grid.PAPER_F_HZ[-1] == 2265600000.0
    low, high = pair_grid.PAPER_S_RANGE_MPS
    steps = int(round((high - low) / pair_grid.PAPER_S_STEP_MPS))
    assert pair_grid.PAPER_S_MPS == pytest.approx([low + pair_grid.PAPER_S_STEP_MPS * k for k in range(steps + 1)])
    assert pair_grid.PAPER_S_MPS[-1] == high


def test_tolerances_tell_khz_apart_and_match_within_a_khz():
    assert pair_grid.F_MATCH_TOLERANCE_HZ < 1000.0          # sysfs rounds to 1 kHz; the table steps 76.8 MHz
    assert max(pair_grid.XAVIER_CARMEL_FREQUENCIES_KHZ) < pair_grid.MIN_PLAUSIBLE_F_HZ   # a kHz value is refused
    assert min(pair_grid.XAVIER_CARMEL_FREQUENCIES_HZ) > pair_grid.MIN_PLAUSIBLE_F_HZ
