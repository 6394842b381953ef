"""Fuzz the profile CSV reader: any bytes load or raise ProfileError naming the file, one line."""
import io
import os

from hypothesis import given

from fuzz_mutations import FUZZ_SETTINGS, assert_reader_error, files_for
from pecc_ros1.profile import Profile, ProfileError

ROOT = os.path.join(os.path.dirname(__file__), '..', '..')
with io.open(os.path.join(ROOT, 'config', 'profiles', 'xavier_reference.csv'), 'rb') as _stream:
    _LINES = _stream.read().split(b'\n')
# The shipped profile's comments, header and a 3 x 3 corner of its grid: small enough to mutate quickly.
_HEADER = next(index for index, line in enumerate(_LINES) if line.startswith(b'f_hz'))
VALID = b'\n'.join(_LINES[:_HEADER + 1] + [
    line for line in _LINES[_HEADER + 1:]
    if line.split(b',')[0] in (b'1113600000', b'1190400000', b'2265600000') and line.split(b',')[1] in
    (b'0.4', b'0.8', b'2.4')]) + b'\n'


def test_the_seed_file_is_valid(tmp_path):
    path = tmp_path / 'profile.csv'
    path.write_bytes(VALID)
    assert Profile.from_csv(str(path)).pair_count == 9


@FUZZ_SETTINGS
@given(data=files_for(VALID))
def test_any_file_loads_or_is_a_profile_error(tmp_path_factory, data):
    path = str(tmp_path_factory.mktemp('fuzz') / 'profile.csv')
    with open(path, 'wb') as stream:
        stream.write(data)
    try:
        profile = Profile.from_csv(path)
    except ProfileError as error:
        assert_reader_error(error, path)
    else:
        assert profile.pair_count >= 1
