import math

import numpy as np
import pytest

from pecc_ros1.profile import Profile, ProfileError

GOOD = """# made by hand
f_hz,s_max,power_w,rd_m,avg_speed_mps
1000000000,0.4,10,0.1,0.38
1000000000,0.8,12,0.3,0.7
2000000000,0.4,14,0.05,0.39
2000000000,0.8,16,0.2,0.75
"""


def write(tmp_path, text, name='p.csv'):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_loads_grid_extra_columns_and_comments(tmp_path):
    profile = Profile.from_csv(write(tmp_path, GOOD))
    assert list(profile.f_hz) == [1e9, 2e9]
    assert list(profile.s_max_mps) == [0.4, 0.8]
    assert profile.power_w[1, 0] == 14
    assert profile.extra['avg_speed_mps'][0, 1] == 0.7
    assert profile.comments == ['made by hand']
    assert profile.lookup(2.1e9, 0.79) == (16.0, 0.2)
    assert profile.pair_j_per_m[1] == pytest.approx(12 / 0.8)


def test_a_text_column_is_ignored_and_named(tmp_path):
    text = ('f_hz,s_max,power_w,rd_m,note,runs\n1e9,0.4,10,0.1,slow,5\n1e9,0.8,12,0.2,,5\n'
            '2e9,0.4,14,0.1,ok,5\n2e9,0.8,16,0.2,ok,5\n')
    profile = Profile.from_csv(write(tmp_path, text))
    assert profile.ignored_columns == ['note']
    assert sorted(profile.extra) == ['runs'] and profile.extra['runs'][1, 1] == 5.0
    assert profile.lookup(2e9, 0.8) == (16.0, 0.2)


def test_row_order_does_not_matter(tmp_path):
    lines = GOOD.strip().split('\n')
    shuffled = '\n'.join(lines[:2] + lines[:1:-1]) + '\n'
    a = Profile.from_csv(write(tmp_path, GOOD, 'a.csv'))
    b = Profile.from_csv(write(tmp_path, shuffled, 'b.csv'))
    assert np.array_equal(a.power_w, b.power_w)


def test_round_trip(tmp_path, xavier_profile):
    path = str(tmp_path / 'x.csv')
    xavier_profile.write_csv(path)
    again = Profile.from_csv(path)
    assert np.allclose(again.power_w, xavier_profile.power_w)
    assert np.allclose(again.rd_m, xavier_profile.rd_m)
    assert again.pair_count == 16 * 51


@pytest.mark.parametrize('text, fragments', [
    ('', ['empty profile']),
    ('f_hz,s_max,power_w\n1,1,1\n', ['lacks the field', 'rd_m']),
    ('f_hz,s_max,power_w,rd_m\n', ['no rows']),
    ('f_hz,s_max,power_w,rd_m\n1e9,0.4,10,0.1\n1e9,0.4,11,0.1\n', [':3: ', 'duplicate pair']),
    ('f_hz,s_max,power_w,rd_m\n1e9,0.4,10,0.1\n2e9,0.8,11,0.1\n', ['not rectangular', 'missing']),
    ('f_hz,s_max,power_w,rd_m\n1e9,0.4,nan,0.1\n', [':2: power_w:', 'not finite']),
    ('f_hz,s_max,power_w,rd_m\n1e9,0.4,inf,0.1\n', [':2: power_w:', 'not finite']),
    ('f_hz,s_max,power_w,rd_m\n1e9,0.4,abc,0.1\n', [':2: power_w:', 'not a number']),
    ('f_hz,s_max,power_w,rd_m\n1e9,0.4,0,0.1\n', [':2: power_w:', 'plausible range (0, 2000] W']),
    ('f_hz,s_max,power_w,rd_m\n1e9,-0.4,5,0.1\n', [':2: s_max:', 'plausible range']),
    ('f_hz,s_max,power_w,rd_m\n1e9,0.4,5,-0.1\n', [':2: rd_m:', 'plausible range [0, 100] m']),
    ('f_hz,s_max,power_w,rd_m\n1e9,0.4,5\n', [':2: fields:']),
    ('# a comment\nf_hz,s_max,power_w,rd_m\n1e9,0.4,5,0.1\n1e9,0.8,x,0.1\n', [':4: power_w:']),
    # avg_speed_mps is read by calibration and the oracle: a bad cell there is an error, not a text column.
    ('f_hz,s_max,power_w,rd_m,avg_speed_mps\n1e9,0.4,5,0.1,0.3\n1e9,0.8,5,0.1,fast\n',
     [':3: avg_speed_mps:', 'not a number']),
])
def test_validation_names_file_row_and_field(tmp_path, text, fragments):
    path = write(tmp_path, text)
    with pytest.raises(ProfileError) as caught:
        Profile.from_csv(path)
    message = str(caught.value)
    assert path in message
    for fragment in fragments:
        assert fragment in message


def test_missing_file_is_a_profile_error(tmp_path):
    with pytest.raises(ProfileError) as caught:
        Profile.from_csv(str(tmp_path / 'absent.csv'))
    assert 'absent.csv' in str(caught.value)


def test_shipped_reference_profile_loads_on_the_xavier_grid():
    import os
    path = os.path.join(os.path.dirname(__file__), '..', '..', 'config', 'profiles', 'xavier_reference.csv')
    profile = Profile.from_csv(path)
    assert profile.f_hz.size == 16 and profile.f_hz[0] == 1113600e3 and profile.f_hz[-1] == 2265600e3
    assert profile.s_max_mps.size == 51
    assert profile.s_max_mps[0] == pytest.approx(0.4) and profile.s_max_mps[-1] == pytest.approx(2.4)
    assert all(math.isfinite(v) for v in profile.pair_j_per_m)


def test_restricted_keeps_only_the_speeds_up_to_the_ceiling(tmp_path):
    profile = Profile.from_csv(write(tmp_path, GOOD))
    slow = profile.restricted(0.6)
    assert list(slow.s_max_mps) == [0.4] and list(slow.f_hz) == [1e9, 2e9]
    assert slow.power_w.tolist() == [[10.0], [14.0]] and slow.rd_m.tolist() == [[0.1], [0.05]]
    assert slow.extra['avg_speed_mps'].tolist() == [[0.38], [0.39]]
    assert slow.pair_count == 2 and slow.s_max_limit_mps == 0.4
    assert slow.comments[-1] == 'restricted to s_max <= 0.6 m/s'
    assert list(profile.s_max_mps) == [0.4, 0.8], 'the original is untouched'
    # A ceiling equal to a column keeps it, even one written with a rounding error.
    assert list(profile.restricted(0.8 - 1e-12).s_max_mps) == [0.4, 0.8]
    assert list(profile.restricted(5.0).s_max_mps) == [0.4, 0.8]


@pytest.mark.parametrize('ceiling', [0.3, 0.0, -1.0, float('nan'), float('inf')])
def test_restricted_refuses_a_ceiling_that_leaves_nothing_or_is_not_a_speed(tmp_path, ceiling):
    profile = Profile.from_csv(write(tmp_path, GOOD))
    with pytest.raises(ProfileError) as caught:
        profile.restricted(ceiling)
    assert 'p.csv' in str(caught.value)
