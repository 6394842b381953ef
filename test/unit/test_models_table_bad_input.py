"""models_table: it never writes a table the profile reader would refuse; a write that fails is one line."""
import os

import hand_built_models as hb
from pecc_ros1.models.table_cli import main
from pecc_ros1.profile import Profile


def test_a_table_beyond_the_plausible_speeds_is_not_written(tmp_path, capsys):
    hb.write_models_dir(str(tmp_path / 'models'))
    out = str(tmp_path / 'profile.csv')
    assert main(['--models-dir', str(tmp_path / 'models'), '--out', out, '--s-max', '20', '--s-step', '0.4']) == 2
    err = capsys.readouterr().err
    assert err.endswith('models_table: error: the table would not load: %s:34: s_max: 10.4 m/s is outside the '
                        'plausible range (0.01, 10] m/s\n' % out), err
    assert not os.path.exists(out)


def test_an_output_that_cannot_be_written_is_one_line(tmp_path, capsys):
    hb.write_models_dir(str(tmp_path / 'models'))
    out = str(tmp_path / 'no' / 'such' / 'dir' / 'profile.csv')
    assert main(['--models-dir', str(tmp_path / 'models'), '--out', out]) == 2
    assert capsys.readouterr().err == 'models_table: error: %s: cannot write it: No such file or directory\n' % out


def test_a_good_table_is_written_as_the_reader_reads_it(tmp_path):
    hb.write_models_dir(str(tmp_path / 'models'))
    out = str(tmp_path / 'profile.csv')
    assert main(['--models-dir', str(tmp_path / 'models'), '--out', out]) == 0
    assert Profile.from_csv(out).pair_count == 16 * 51
