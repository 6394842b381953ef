"""The profile reader refuses implausible values, encodings and headers with FILE:LINE: field: what."""
import pytest

from pecc_ros1.profile import MAX_PROFILE_BYTES, Profile, ProfileError

HEADER = 'f_hz,s_max,power_w,rd_m\n'
GOOD_ROWS = '1000000000,0.4,10,0.1\n1000000000,0.8,12,0.3\n2000000000,0.4,14,0.05\n2000000000,0.8,16,0.2\n'


def refused(tmp_path, data, name='p.csv'):
    path = tmp_path / name
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(data)
    with pytest.raises(ProfileError) as caught:
        Profile.from_csv(str(path))
    message = str(caught.value)
    assert message.startswith(str(path) + ':'), message
    assert '\n' not in message
    return message[len(str(path)):]


@pytest.mark.parametrize('row, expected', [
    # sysfs cpufreq speaks kHz: 2265600 kHz is the Xavier's 2.2656 GHz
    ('2265600,0.4,10,0.1', ':2: f_hz: 2.2656e+06 Hz is outside the plausible range (1e+07, 1e+10] Hz; '
                           'it looks like kHz (sysfs cpufreq\'s unit): 2265600000 Hz is 2.2656 GHz'),
    ('2265.6,0.4,10,0.1', ':2: f_hz: 2265.6 Hz is outside the plausible range (1e+07, 1e+10] Hz; '
                          'it looks like MHz: 2265600000 Hz is 2.2656 GHz'),
    ('2.2656,0.4,10,0.1', ':2: f_hz: 2.2656 Hz is outside the plausible range (1e+07, 1e+10] Hz; '
                          'it looks like GHz: 2265600000 Hz is 2.2656 GHz'),
    ('2e10,0.4,10,0.1', ':2: f_hz: 2e+10 Hz is outside the plausible range (1e+07, 1e+10] Hz'),
    ('1e9,0.005,10,0.1', ':2: s_max: 0.005 m/s is outside the plausible range (0.01, 10] m/s'),
    ('1e9,40,10,0.1', ':2: s_max: 40 m/s is outside the plausible range (0.01, 10] m/s'),
    ('1e9,0.4,24000,0.1', ':2: power_w: 24000 W is outside the plausible range (0, 2000] W; '
                          'it looks like mW (the INA sysfs unit): 24 W'),
    ('1e9,0.4,3e7,0.1', ':2: power_w: 3e+07 W is outside the plausible range (0, 2000] W'),
    ('1e9,0.4,10,140', ':2: rd_m: 140 m is outside the plausible range [0, 100] m'),
])
def test_an_implausible_value_names_line_field_and_the_unit_it_looks_like(tmp_path, row, expected):
    assert refused(tmp_path, HEADER + row + '\n') == expected


def test_the_range_edges_are_accepted(tmp_path):
    path = tmp_path / 'edges.csv'
    path.write_text(HEADER + '1e10,10,2000,100\n1e10,0.0101,0.001,0\n10000001,10,1,0\n10000001,0.0101,1,0\n')
    profile = Profile.from_csv(str(path))
    assert profile.f_hz.tolist() == [10000001.0, 1e10] and profile.s_max_mps.tolist() == [0.0101, 10.0]


def test_a_utf8_bom_is_accepted(tmp_path):
    path = tmp_path / 'bom.csv'
    path.write_bytes(b'\xef\xbb\xbf' + (HEADER + GOOD_ROWS).encode('utf-8'))
    assert Profile.from_csv(str(path)).pair_count == 4
    commented = tmp_path / 'bom_comment.csv'
    commented.write_bytes(b'\xef\xbb\xbf# from a spreadsheet\n' + (HEADER + GOOD_ROWS).encode('utf-8'))
    assert Profile.from_csv(str(commented)).comments == ['from a spreadsheet']


def test_non_utf8_text_is_one_line_naming_the_file_and_line(tmp_path):
    latin1 = (HEADER + '# caf\xe9\n').encode('latin-1')
    assert refused(tmp_path, latin1) == ':2: not UTF-8 text (byte 0xe9 at offset 29): not a profile'


def test_a_binary_file_is_refused(tmp_path):
    assert refused(tmp_path, b'\x00\x01\x02PK\x03\x04') == ': a binary file, not a profile CSV (it holds NUL bytes)'
    assert 'not UTF-8' in refused(tmp_path, bytes(range(256)) * 4, 'random.bin')


def test_a_duplicate_column_is_named(tmp_path):
    assert refused(tmp_path, 'f_hz,s_max,power_w,rd_m,power_w\n1e9,0.4,10,0.1,11\n') == \
        ':1: power_w: the header repeats this column'


def test_an_open_quote_is_a_profile_error(tmp_path):
    assert refused(tmp_path, HEADER + '1e9,0.4,"10' + 'x' * 200000 + '\n').startswith(': not a CSV table:')


def test_a_file_beyond_the_size_bound_is_refused_without_reading_it_all(tmp_path):
    message = refused(tmp_path, HEADER + '#' * (MAX_PROFILE_BYTES + 10))
    assert message == ': larger than %d bytes: not a profile' % MAX_PROFILE_BYTES


def test_a_directory_and_a_missing_file(tmp_path):
    with pytest.raises(ProfileError, match='cannot read the profile: Is a directory'):
        Profile.from_csv(str(tmp_path))
    with pytest.raises(ProfileError, match='absent.csv: cannot read the profile: No such file'):
        Profile.from_csv(str(tmp_path / 'absent.csv'))
