"""Fuzz the sweep log reader: any bytes read or raise SweepLogError naming the file, one line."""
import os

import pytest
from hypothesis import given

from fuzz_mutations import FUZZ_SETTINGS, assert_reader_error, files_for
from pecc_ros1.sweep_log import MAX_SWEEP_LOG_BYTES, SweepLog, SweepLogError, header_for, read_runs

HEADER = header_for(['power_cpu_w', 'power_motors_w'])
ROWS = [
    [1113600000, 0.4, 0, 'AB', 80.5, 30.2, 2232.5, 27.7, 6.1, 18.0, 0.36, 0.41, 0.52, 0.375, 0.14, 1],
    [1113600000, 0.8, 0, 'AB', 45.0, 30.1, 1500.0, 33.3, 6.2, 24.0, 0.4, 0.5, 0.6, 0.7, 0.3, 1],
    [2265600000, 0.4, 1, 'AB', 79.0, 30.3, 2400.0, 30.4, 9.0, 18.2, 'nan', 'nan', 'nan', 0.38, 'nan', 0],
]
VALID = ('\n'.join(','.join(str(cell) for cell in row) for row in [HEADER] + ROWS) + '\n').encode('utf-8')


def test_the_seed_file_is_valid(tmp_path):
    path = tmp_path / 'sweep.csv'
    path.write_bytes(VALID)
    runs = read_runs(str(path))
    assert len(runs) == 3 and runs[2]['succeeded'] is False


@FUZZ_SETTINGS
@given(data=files_for(VALID))
def test_any_file_reads_or_is_a_sweep_log_error(tmp_path_factory, data):
    path = str(tmp_path_factory.mktemp('fuzz') / 'sweep.csv')
    with open(path, 'wb') as stream:
        stream.write(data)
    try:
        log = SweepLog(path)
    except SweepLogError as error:
        assert_reader_error(error, path)
    else:
        assert len(log.completed_keys()) == len(log.runs())


@pytest.mark.parametrize('path', ['/dev/full', '/dev/zero', '/dev/null'])
def test_a_device_is_refused_without_reading_it(path):
    if not os.path.exists(path):
        pytest.skip('%s is not on this machine' % path)
    with pytest.raises(SweepLogError, match='^%s: not a regular file' % path):
        SweepLog(path)
    with pytest.raises(SweepLogError, match='^%s: not a regular file' % path):
        read_runs(path)


def test_a_log_beyond_the_bound_is_refused(tmp_path):
    path = tmp_path / 'huge.csv'
    with open(str(path), 'wb') as stream:
        stream.write(VALID)
        stream.truncate(MAX_SWEEP_LOG_BYTES + 1)  # sparse: no disk used
    with pytest.raises(SweepLogError, match='larger than %d bytes' % MAX_SWEEP_LOG_BYTES):
        read_runs(str(path))


def test_a_cell_beyond_the_csv_field_limit_is_named(tmp_path):
    path = tmp_path / 'sweep.csv'
    path.write_bytes(VALID + b'1e9,0.4,5,"' + b'x' * 200000 + b'",1\n')
    with pytest.raises(SweepLogError, match='^%s: line 5: not a CSV row: field larger than field limit' % path):
        read_runs(str(path))
