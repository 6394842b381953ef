"""pecc_solve: one PECC or EE decision over a profile, from the command line.

    rosrun pecc_ros1 pecc_solve --profile FILE.csv --rd-des 0.5 --ebpm 25 [--omega 1] \
        [--policy pecc|ee] [--solver exact|milp] [--json]

Exit status 0 with the decision, 2 for a bad profile or bad arguments (the message says why).
"""
import argparse
import json
import math
import sys

from pecc_ros1.decide import OMEGA_MAX, SOLVER_EXACT, SOLVER_MILP, choose_ee, choose_pecc
from pecc_ros1.profile import Profile, ProfileError

JSON_KEYS = ('f_hz', 's_max', 'power_w', 'rd_m', 'j_per_m', 'epsilon', 'rd_feasible')


def build_parser():
    parser = argparse.ArgumentParser(prog='pecc_solve',
                                     description='Choose the (f, s_max) pair for a per-metre energy budget.')
    parser.add_argument('--profile', required=True, help='lookup table CSV (f_hz,s_max,power_w,rd_m)')
    parser.add_argument('--rd-des', type=float, required=True, help='desired maximum reaction distance RD_des [m]')
    parser.add_argument('--ebpm', type=float, default=math.inf,
                        help='per-metre energy budget E_bpm [J/m] (PECC only; default: unconstrained)')
    parser.add_argument('--omega', type=float, default=1.0,
                        help='penalty weight on epsilon (paper Eq. 1), per J/m, within [0, %g]' % OMEGA_MAX)
    parser.add_argument('--policy', choices=('pecc', 'ee'), default='pecc')
    parser.add_argument('--solver', choices=(SOLVER_EXACT, SOLVER_MILP), default=SOLVER_EXACT)
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    return parser


def decision_json(decision):
    return {'f_hz': decision.f_hz, 's_max': decision.s_max_mps, 'power_w': decision.power_w,
            'rd_m': decision.rd_m, 'j_per_m': decision.j_per_m, 'epsilon': decision.epsilon_j_per_m,
            'rd_feasible': decision.rd_feasible}


def argument_error(args):
    # type: (argparse.Namespace) -> str
    """What is wrong with the numeric flags, or ''."""
    for flag, value in (('--rd-des', args.rd_des), ('--ebpm', args.ebpm), ('--omega', args.omega)):
        if math.isnan(value):
            return '%s: not a number' % flag
    if not 0.0 <= args.omega <= OMEGA_MAX:
        return ('--omega: %g is outside [0, %g] per J/m (pecc_node\'s range: above it the time terms no '
                'longer count and the objective overflows)' % (args.omega, OMEGA_MAX))
    return ''


def main(argv=None):
    args = build_parser().parse_args(argv)
    problem = argument_error(args)
    if problem:
        sys.stderr.write('pecc_solve: error: %s\n' % problem)
        return 2
    try:
        profile = Profile.from_csv(args.profile)
    except ProfileError as error:
        sys.stderr.write('pecc_solve: error: %s\n' % error)
        return 2
    if args.policy == 'ee':
        decision = choose_ee(profile, args.rd_des)
    else:
        decision = choose_pecc(profile, args.rd_des, args.ebpm, args.omega, args.solver)
    if args.json:
        print(json.dumps(decision_json(decision), sort_keys=True))
    else:
        print('%s pair: f = %.4f GHz, s_max = %.2f m/s; predicted %.2f W, %.3f J/m, RD %.3f m; '
              'epsilon %.3f J/m; RD feasible: %s'
              % (args.policy.upper(), decision.f_hz / 1e9, decision.s_max_mps, decision.power_w,
                 decision.j_per_m, decision.rd_m, decision.epsilon_j_per_m, decision.rd_feasible))
    return 0
