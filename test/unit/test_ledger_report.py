"""pecc_ledger_report: the table, the flags, the plots, bad lines by number, never a traceback."""
import csv
import json

import pytest
from hypothesis import given

from fuzz_mutations import FUZZ_SETTINGS, files_for
from pecc_ros1.ledger_report import PLOT_FILES, main, read_rows


def record(task_id, budget_j, energy_j, distance_m=40.0, estimated_j=0.0, decisions=2):
    return {'task_id': task_id, 'mode': 'pecc_cal', 'budget_j': budget_j, 'energy_j': energy_j,
            'estimated_energy_j': estimated_j, 'ebu': energy_j / budget_j, 'duration_s': 50.0,
            'distance_m': distance_m, 'outcome': 'succeeded',
            'decisions': [{'f_hz': 1113600000.0, 's_max_mps': 0.8}] * decisions}


def write(tmp_path, lines):
    path = tmp_path / 'ledger.jsonl'
    path.write_text(''.join((line if isinstance(line, str) else json.dumps(line)) + '\n' for line in lines))
    return str(path)


def table(out_dir):
    with open(str(out_dir / 'tasks.csv')) as stream:
        return list(csv.DictReader(stream))


def test_the_table_has_a_row_a_task_with_its_figures(tmp_path, capsys):
    path = write(tmp_path, [record('a', 1000.0, 900.0, decisions=3), record('b', 500.0, 600.0)])
    assert main([path, '--out', str(tmp_path / 'out')]) == 0
    rows = table(tmp_path / 'out')
    assert [row['task_id'] for row in rows] == ['a', 'b']
    assert rows[0]['budget_j'] == '1000' and rows[0]['energy_j'] == '900' and rows[0]['ebu'] == '0.9'
    assert rows[0]['duration_s'] == '50' and rows[0]['distance_m'] == '40'
    assert rows[0]['outcome'] == 'succeeded' and rows[0]['decisions'] == '3'
    assert (rows[0]['flags'], rows[1]['flags']) == ('', 'overrun')
    out = capsys.readouterr().out
    assert '2 task(s), 0 bad line(s) skipped' in out
    assert '1 task(s) overrun (EBU > 1)\n  line 2 task b: EBU 1.2' in out


def test_a_task_whose_energy_is_largely_estimated_is_flagged(tmp_path, capsys):
    path = write(tmp_path, [record('a', 1000.0, 900.0, estimated_j=45.0), record('b', 1000.0, 900.0, estimated_j=46.0)])
    assert main([path, '--out', str(tmp_path / 'out')]) == 0
    assert [row['flags'] for row in table(tmp_path / 'out')] == ['', 'estimated']
    assert '1 task(s) estimated energy above 5 %\n  line 2 task b:' in capsys.readouterr().out


def test_bad_lines_are_reported_by_number_and_skipped(tmp_path, capsys):
    path = write(tmp_path, [record('a', 1000.0, 900.0), 'not json', '[1, 2]',
                            {'task_id': 'x', 'energy_j': 'lots'}, {'task_id': 'y'}, record('b', 1000.0, 800.0)])
    assert main([path, '--out', str(tmp_path / 'out')]) == 0
    assert [row['line'] for row in table(tmp_path / 'out')] == ['1', '6']
    out = capsys.readouterr().out
    assert '2 task(s), 4 bad line(s) skipped' in out
    assert '%s:2: skipped: not valid JSON' % path in out
    assert '%s:3: skipped: not a JSON object' % path in out
    assert "%s:4: skipped: energy_j is not a finite number: 'lots'" % path in out
    assert '%s:5: skipped: no energy_j' % path in out


def test_the_plots_are_written_as_png(tmp_path):
    pytest.importorskip('matplotlib')
    path = write(tmp_path, [record('a', 1000.0, 900.0), record('b', 500.0, 600.0)])
    assert main([path, '--out', str(tmp_path / 'out')]) == 0
    for name in PLOT_FILES:
        assert (tmp_path / 'out' / name).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_no_plots_writes_no_png(tmp_path):
    path = write(tmp_path, [record('a', 1000.0, 900.0)])
    assert main([path, '--out', str(tmp_path / 'out'), '--no-plots']) == 0
    assert sorted(p.name for p in (tmp_path / 'out').iterdir()) == ['summary.txt', 'tasks.csv']


def test_a_ledger_that_cannot_be_read_is_one_line_and_status_2(tmp_path, capsys):
    assert main([str(tmp_path / 'absent.jsonl'), '--out', str(tmp_path / 'out')]) == 2
    assert capsys.readouterr().err == ('pecc_ledger_report: error: %s: No such file or directory\n'
                                       % (tmp_path / 'absent.jsonl'))


def test_an_output_directory_that_cannot_be_made_is_status_2(tmp_path, capsys):
    path = write(tmp_path, [record('a', 1000.0, 900.0)])
    (tmp_path / 'file').write_text('')
    assert main([path, '--out', str(tmp_path / 'file' / 'out')]) == 2
    assert capsys.readouterr().err.startswith('pecc_ledger_report: error: ')


def test_a_zero_budget_has_no_ebu_and_no_flag(tmp_path):
    rows, bad = read_rows(write(tmp_path, [dict(record('a', 1000.0, 900.0), budget_j=0.0)]))
    assert bad == [] and rows[0].ebu is None and rows[0].flags == []


VALID = b''.join(json.dumps(record(name, 1000.0, energy_j)).encode('utf-8') + b'\n'
                 for name, energy_j in (('a', 900.0), ('b', 1100.0), ('c', 10.0)))


@FUZZ_SETTINGS
@given(data=files_for(VALID))
def test_any_ledger_gives_a_report(tmp_path_factory, data):
    work = tmp_path_factory.mktemp('fuzz')
    path = work / 'ledger.jsonl'
    path.write_bytes(data)
    rows, bad = read_rows(str(path))
    lines = [number for number, _ in bad] + [row.line for row in rows]
    assert len(lines) == len(set(lines))
    assert main([str(path), '--out', str(work / 'out'), '--no-plots']) == 0


def test_plots_that_matplotlib_cannot_draw_are_reported_not_raised(tmp_path, capsys):
    pytest.importorskip('matplotlib')
    path = write(tmp_path, [dict(record('a', 1e-300, 1e308), distance_m=1e308)])
    assert main([path, '--out', str(tmp_path / 'out')]) == 0
    assert 'plots not written: matplotlib: ' in capsys.readouterr().out
    assert [row['task_id'] for row in table(tmp_path / 'out')] == ['a']


def test_the_plots_of_an_empty_ledger_are_written(tmp_path):
    pytest.importorskip('matplotlib')
    path = write(tmp_path, [''])
    assert main([path, '--out', str(tmp_path / 'out')]) == 0
    assert all((tmp_path / 'out' / name).is_file() for name in PLOT_FILES)
