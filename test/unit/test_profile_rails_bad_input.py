"""The rails a profile's power sums: train_models names them in the profile ('# rails: ...'), from the
sweep log's power_<RAIL>_w columns; pecc_node warns when they differ from the rails it meters."""
import io
import json
import os

import pytest

import hand_built_models as hb
from pecc_ros1.models.base import ModelError
from pecc_ros1.models.cli import main as train_models_main
from pecc_ros1.models.cli import swept_rails
from pecc_ros1.models.table import REPORT_FILE, profile_from_models, read_training_report
from pecc_ros1.profile import Profile, profile_rails, rails_comment, rails_mismatch
from pecc_ros1.sweep_log import SweepLog
from pecc_ros1.testing import synthetic


def test_the_rails_line_round_trips_through_a_profile_csv():
    profile = Profile([1e9, 2e9], [0.4], [[10.0], [12.0]], [[0.1], [0.1]],
                      comments=['made here', rails_comment(['cpu', 'motors'])])
    again = Profile.from_csv_text(profile.to_csv_text())
    assert profile_rails(again.comments) == ['cpu', 'motors']
    assert profile_rails(['made here']) is None


@pytest.mark.parametrize('profiled, metered, expected', [
    (['cpu', 'motors'], ['CPU', 'MOTORS'], ''),
    (['vdd_in', 'motors'], ['VDD IN', 'Motors'], ''),
    (None, ['CPU'], ''),
    (['cpu', 'motors'], ['CPU'], "the profile's power includes motors, which is not metered"),
    (['cpu'], ['CPU', 'GPU'], "GPU is metered but not in the profile's power"),
    (['cpu', 'motors'], ['CPU', 'GPU'],
     "the profile's power includes motors, which is not metered; GPU is metered but not in the profile's power"),
])
def test_rails_mismatch_names_the_missing_rails(profiled, metered, expected):
    assert rails_mismatch(profiled, metered) == expected


def test_swept_rails_are_the_log_rail_columns():
    runs = synthetic.synthetic_runs([1e9], [0.4], runs_per_pair=1, rails=('VDD_IN', 'MOTORS'))
    assert swept_rails(runs) == ['MOTORS', 'VDD_IN']
    assert swept_rails([]) == []


def with_report_rails(directory, rails):
    path = os.path.join(str(directory), REPORT_FILE)
    document = json.load(io.open(path, encoding='utf-8'))
    document['rails'] = rails
    with io.open(path, 'w', encoding='utf-8') as stream:
        stream.write(json.dumps(document) + u'\n')
    return path


def test_a_table_from_models_names_the_rails_of_its_training_report(tmp_path):
    hb.write_models_dir(str(tmp_path))
    with_report_rails(tmp_path, ['cpu', 'motors'])
    profile = profile_from_models(str(tmp_path), s_min_mps=0.4, s_max_mps=2.4, s_step_mps=0.4)
    assert profile_rails(profile.comments) == ['cpu', 'motors']


@pytest.mark.parametrize('rails', [5, 'cpu', [1, 2], {'cpu': 1}])
def test_a_report_with_bad_rails_is_a_model_error(tmp_path, rails):
    hb.write_models_dir(str(tmp_path))
    path = with_report_rails(tmp_path, rails)
    with pytest.raises(ModelError, match='^%s: field rails: expected a list of rail names' % path):
        read_training_report(path)


def test_train_models_writes_the_rails_line(tmp_path):
    pytest.importorskip('torch')
    log = SweepLog(str(tmp_path / 'sweep.csv'))
    for record in synthetic.synthetic_runs([1113600e3, 2265600e3], [0.4, 2.4], runs_per_pair=2, seed=5,
                                           rails=('CPU', 'MOTORS')):
        log.append(record)
    out_dir = str(tmp_path / 'out')
    assert train_models_main(['--runs', log.path, '--out-dir', out_dir, '--s-min', '0.4', '--s-max', '2.4',
                              '--s-step', '0.4', '--epochs', '20', '--hidden', '4', '--quiet', '--no-plots']) == 0
    assert profile_rails(Profile.from_csv(os.path.join(out_dir, 'profile.csv')).comments) == ['CPU', 'MOTORS']
    assert read_training_report(os.path.join(out_dir, REPORT_FILE))['rails'] == ['CPU', 'MOTORS']
