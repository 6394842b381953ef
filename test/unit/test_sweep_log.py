"""The sweep log: resumable appends, crash tolerance, validation that names file, line and field."""
import logging
import math

import pytest

from pecc_ros1.sweep_log import (SweepLog, SweepLogError, header_for, rail_column, read_runs, run_key)


def record(f_hz=1113600000.0, s_max_mps=0.4, run=0, rails=('CPU', 'MOTORS'), **changes):
    values = {
        'f_hz': f_hz, 's_max_mps': s_max_mps, 'run': run, 'route': 'AB', 'duration_s': 50.0, 'distance_m': 20.0,
        'energy_j': 900.0, 'power_w': 18.0, 'latency_mean_s': 0.2, 'latency_p95_s': 0.3, 'latency_max_s': 0.36,
        'avg_speed_mps': 0.39, 'rd_m': 0.14, 'succeeded': True,
    }
    for rail in rails:
        values[rail_column(rail)] = 9.0
    values.update(changes)
    return values


def test_append_then_read_round_trips_types_and_values(tmp_path):
    path = str(tmp_path / 'sweep.csv')
    log = SweepLog(path)
    log.append(record(route='A,B', energy_j=901.25, succeeded=False, latency_p95_s=float('nan')))
    runs = read_runs(path)
    assert len(runs) == 1
    run = runs[0]
    assert run['route'] == 'A,B'  # quoted by the csv writer
    assert run['run'] == 0 and isinstance(run['run'], int)
    assert run['succeeded'] is False
    assert run['energy_j'] == 901.25 and run['f_hz'] == 1113600000.0
    assert math.isnan(run['latency_p95_s'])
    assert run['power_CPU_w'] == 9.0


def test_header_has_the_documented_column_order(tmp_path):
    path = tmp_path / 'sweep.csv'
    SweepLog(str(path)).append(record(rails=('VDD IN', 'CPU')))
    header = path.read_text().splitlines()[0].split(',')
    assert header == header_for(['power_CPU_w', 'power_VDD_IN_w'])
    assert header[:8] == ['f_hz', 's_max_mps', 'run', 'route', 'duration_s', 'distance_m', 'energy_j', 'power_w']
    assert header[-6:] == ['latency_mean_s', 'latency_p95_s', 'latency_max_s', 'avg_speed_mps', 'rd_m', 'succeeded']


def test_a_reopened_log_reports_completed_runs_so_a_rerun_skips_them(tmp_path):
    path = str(tmp_path / 'sweep.csv')
    first = SweepLog(path)
    for run in range(3):
        first.append(record(s_max_mps=0.4 + 0.04 * 5, run=run))
    reopened = SweepLog(path)
    assert reopened.completed_keys() == {run_key(1113600000, 0.6, run) for run in range(3)}
    # 0.4 + 0.04 * 5 != 0.6 in floating point; the key rounding still matches them.
    assert reopened.has_run(1113600000.0, 0.6, 2)
    assert not reopened.has_run(1113600000.0, 0.6, 3)
    planned = [(1113600000.0, 0.6, run) for run in range(5)]
    todo = [p for p in planned if not reopened.has_run(*p)]
    assert todo == [(1113600000.0, 0.6, 3), (1113600000.0, 0.6, 4)]
    reopened.append(record(s_max_mps=0.6, run=3))
    assert len(read_runs(path)) == 4


def test_recording_a_run_twice_is_an_error(tmp_path):
    log = SweepLog(str(tmp_path / 'sweep.csv'))
    log.append(record())
    with pytest.raises(SweepLogError, match='already recorded'):
        log.append(record())


def test_truncated_last_line_is_ignored_with_a_warning_and_cut_before_appending(tmp_path, caplog):
    path = tmp_path / 'sweep.csv'
    log = SweepLog(str(path))
    log.append(record(run=0))
    log.append(record(run=1))
    text = path.read_text()
    path.write_text(text[:-25])  # a crash in the middle of writing run 1
    with caplog.at_level(logging.WARNING):
        runs = read_runs(str(path))
    assert [r['run'] for r in runs] == [0]
    assert 'line 3 is truncated' in caplog.text
    resumed = SweepLog(str(path))
    assert not resumed.has_run(1113600000.0, 0.4, 1)
    resumed.append(record(run=1))
    assert path.read_text() == text  # the partial row is gone, not glued to the new one
    assert [r['run'] for r in read_runs(str(path))] == [0, 1]


def test_a_last_line_without_newline_counts_as_truncated_even_if_it_parses(tmp_path):
    # A number cut short still parses ('0.14' -> '0.1'): only the final newline proves the row complete.
    path = tmp_path / 'sweep.csv'
    SweepLog(str(path)).append(record())
    path.write_text(path.read_text().rstrip('\n'))
    assert read_runs(str(path)) == []


def test_a_truncated_header_alone_is_an_empty_log(tmp_path):
    path = tmp_path / 'sweep.csv'
    path.write_text('f_hz,s_max_mps,ru')
    log = SweepLog(str(path))
    assert log.completed_keys() == set()
    log.append(record())
    assert len(read_runs(str(path))) == 1
    assert path.read_text().startswith('f_hz,s_max_mps,run,route')


def test_rails_are_fixed_by_the_first_row(tmp_path):
    path = str(tmp_path / 'sweep.csv')
    log = SweepLog(path)
    log.append(record(rails=('CPU', 'MOTORS')))
    assert log.rail_columns == ['power_CPU_w', 'power_MOTORS_w']
    with pytest.raises(SweepLogError) as error:
        SweepLog(path).append(record(run=1, rails=('CPU', 'GPU')))
    message = str(error.value)
    assert path in message and 'power_GPU_w' in message and 'power_MOTORS_w' in message
    assert len(read_runs(path)) == 1


def test_a_record_lacking_a_field_or_with_an_unknown_one_is_refused(tmp_path):
    log = SweepLog(str(tmp_path / 'sweep.csv'))
    incomplete = record()
    del incomplete['rd_m']
    with pytest.raises(SweepLogError, match='lacks the field.*rd_m'):
        log.append(incomplete)
    with pytest.raises(SweepLogError, match='unknown field.*energy_kj'):
        log.append(record(energy_kj=1.0))


@pytest.mark.parametrize('field, value, expected', [
    ('energy_j', '-5', 'field energy_j must not be negative'),
    ('rd_m', 'abc', "field rd_m: 'abc' is not a number"),
    ('f_hz', '0', 'field f_hz must be positive'),
    ('run', '1.5', 'field run must be a non-negative integer'),
    ('succeeded', 'yes', 'field succeeded must be 0 or 1'),
    ('power_w', 'inf', 'field power_w'),
])
def test_bad_values_are_reported_with_file_line_and_field(tmp_path, field, value, expected):
    path = tmp_path / 'sweep.csv'
    log = SweepLog(str(path))
    log.append(record(run=0))
    log.append(record(run=1))
    lines = path.read_text().splitlines()
    header = lines[0].split(',')
    cells = lines[2].split(',')
    cells[header.index(field)] = value
    lines[2] = ','.join(cells)
    path.write_text('\n'.join(lines) + '\n')
    with pytest.raises(SweepLogError) as error:
        read_runs(str(path))
    assert '%s: line 3: ' % path in str(error.value)
    assert expected in str(error.value)


def test_header_problems_are_named(tmp_path):
    path = tmp_path / 'sweep.csv'
    path.write_text('f_hz,s_max_mps,run\n')
    with pytest.raises(SweepLogError, match='line 1: the header lacks the field.*route'):
        read_runs(str(path))
    path.write_text(','.join(header_for([]) + ['cpu_temp_c']) + '\n')
    with pytest.raises(SweepLogError, match='unknown field.*cpu_temp_c'):
        read_runs(str(path))


def test_a_row_with_a_wrong_number_of_fields_is_reported(tmp_path):
    path = tmp_path / 'sweep.csv'
    SweepLog(str(path)).append(record())
    with path.open('a') as stream:
        stream.write('1,2,3\n')
    with pytest.raises(SweepLogError, match='line 3: 3 fields, the header has 16'):
        read_runs(str(path))


def test_duplicate_rows_in_a_file_are_reported_with_both_lines(tmp_path):
    path = tmp_path / 'sweep.csv'
    SweepLog(str(path)).append(record())
    lines = path.read_text().splitlines()
    path.write_text('\n'.join(lines + [lines[1]]) + '\n')
    with pytest.raises(SweepLogError, match='line 3: .* repeats line 2'):
        read_runs(str(path))


def test_an_unwritable_log_is_an_error_naming_it(tmp_path):
    path = str(tmp_path / 'no_such_dir' / 'sweep.csv')
    with pytest.raises(SweepLogError, match='cannot write the sweep log'):
        SweepLog(path).append(record())


def test_missing_file_is_an_error_naming_it(tmp_path):
    with pytest.raises(SweepLogError, match='no such sweep log'):
        read_runs(str(tmp_path / 'absent.csv'))


def test_rail_column_sanitises_names():
    assert rail_column('VDD_IN') == 'power_VDD_IN_w'
    assert rail_column(' CPU GPU ') == 'power_CPU_GPU_w'
    with pytest.raises(SweepLogError):
        rail_column('  ')
