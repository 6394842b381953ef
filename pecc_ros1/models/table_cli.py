"""models_table: the lookup table for any grid from saved models, with numpy alone (no torch: on the robot).

    rosrun pecc_ros1 models_table --models-dir DIR --out profile.csv
        [--f-hz LIST | --f-from-cpufreq [--cpufreq-root PATH]] [--s-min 0.4 --s-max 2.4 --s-step 0.04]
        [--model-class module:Class]

DIR is what train_models wrote (power_model.json, rd_model.json, avg_speed_model.json if any,
training_report.json). F: --f-hz in Hz; or --f-from-cpufreq, the robot's scaling_available_frequencies
within the models' profiled frequency range; default, the frequencies profiled (training_report.json).
The CSV has train_models' columns and provenance lines, and a last one saying who built it when.
Exit status 2 on bad input (a model file, a field, an option), with a message naming it.
"""
import argparse
import io
import logging
import sys
from typing import Optional, Sequence

from pecc_ros1.hardware.cpufreq import DEFAULT_ROOT as DEFAULT_CPUFREQ_ROOT
from pecc_ros1.models import table
from pecc_ros1.models.base import ModelError
from pecc_ros1.models.cli import add_speed_grid_arguments
from pecc_ros1.profile import Profile, ProfileError


def build_parser():
    # type: () -> argparse.ArgumentParser
    parser = argparse.ArgumentParser(
        prog='models_table', description='Write the F x S lookup table (profile CSV) from the models train_models '
        'saved, with numpy only (torch is not needed).')
    parser.add_argument('--models-dir', required=True, help='the directory train_models wrote (--out-dir)')
    parser.add_argument('--out', required=True, help='the profile CSV to write')
    frequencies = parser.add_mutually_exclusive_group()
    frequencies.add_argument('--f-hz', help='the table\'s frequencies F, comma-separated, in Hz')
    frequencies.add_argument('--f-from-cpufreq', action='store_true',
                             help='F = this machine\'s scaling_available_frequencies within the models\' profiled '
                             'range (default: F = the profiled frequencies, from training_report.json)')
    parser.add_argument('--cpufreq-root', default=DEFAULT_CPUFREQ_ROOT,
                        help='sysfs cpu root for --f-from-cpufreq (default %s)' % DEFAULT_CPUFREQ_ROOT)
    add_speed_grid_arguments(parser)
    parser.add_argument('--model-class', help='model plugin module:Class for every file (default: the classes '
                        'training_report.json names, else pecc_ros1.models.mlp:MlpModel)')
    return parser


def main(argv=None):
    # type: (Optional[Sequence[str]]) -> int
    logging.basicConfig(level=logging.WARNING, format='%(levelname)s %(name)s: %(message)s')
    args = build_parser().parse_args(argv)
    try:
        f_hz_list = table.parse_f_hz_list(args.f_hz, '--f-hz') if args.f_hz else None
        profile = table.profile_from_models(args.models_dir, f_hz_list,
                                            cpufreq_root=args.cpufreq_root if args.f_from_cpufreq else None,
                                            s_min_mps=args.s_min, s_max_mps=args.s_max, s_step_mps=args.s_step,
                                            model_spec=args.model_class, tool='models_table',
                                            f_advice=('give --f-hz' if args.f_from_cpufreq
                                                      else 'give --f-hz or --f-from-cpufreq'))
    except (table.TableError, ModelError, ProfileError) as error:
        sys.stderr.write('models_table: error: %s\n' % error)
        return 2
    text = profile.to_csv_text()
    try:
        Profile.from_csv_text(text, source=args.out)  # never write a table the profile reader refuses
    except ProfileError as error:
        sys.stderr.write('models_table: error: the table would not load: %s\n' % error)
        return 2
    try:
        with io.open(args.out, 'w', encoding='utf-8') as stream:
            stream.write(text)
    except (IOError, OSError) as error:
        sys.stderr.write('models_table: error: %s: cannot write it: %s\n' % (args.out, error.strerror or error))
        return 2
    sys.stdout.write('models_table: %d frequencies (%.4g..%.4g GHz) x %d speed caps (%g..%g m/s) = %d pairs -> %s\n'
                     % (profile.f_hz.size, profile.f_hz[0] / 1e9, profile.f_hz[-1] / 1e9, profile.s_max_mps.size,
                        profile.s_max_mps[0], profile.s_max_mps[-1], profile.pair_count, args.out))
    return 0
