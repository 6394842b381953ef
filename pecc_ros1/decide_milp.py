"""The paper's MILP (Eq. 1-7) through PuLP + CBC: the independent reference for the exact solver in
decide.py.

Binary x_i per pair, continuous epsilon >= 0:

    min  sum_i x_i [(f_max - f_i)/f_max + (S_max - s_i)/S_max] + omega * epsilon
    s.t. sum_i x_i = 1
         sum_i x_i RD_i <= RD_des
         sum_i x_i (P_i / s_i) <= E_bpm + epsilon      (dropped when E_bpm is +inf)

Every pair gets a variable and CBC enforces RD_des itself, and the objective's coefficients are written
out here from the paper rather than taken from decide.py: a reference that shared the exact solver's
code could not catch its mistakes. PuLP is imported here only, so the node runtime never loads it
unless the MILP solver is asked for.
"""
import collections
import math

MilpSolution = collections.namedtuple('MilpSolution', 'index objective epsilon_j_per_m')


def solve_milp(profile, rd_des_m, budget_j_per_m, omega, j_per_m):
    """CBC's optimal pair (its flat index in the profile), objective value and epsilon [J/m].

    Raises RuntimeError when CBC does not prove optimality (no RD-feasible pair: the model is infeasible).
    omega must be within decide.OMEGA_MAX (choose_pecc checks it): near 1e308 the objective's coefficients
    overflow CBC's range and it calls the model infeasible; inf is refused by PuLP.
    """
    import pulp

    f_max_hz = float(max(profile.pair_f_hz))
    s_top_mps = float(max(profile.pair_s_max_mps))
    problem = pulp.LpProblem('pecc', pulp.LpMinimize)
    choice = [pulp.LpVariable('x_%d' % i, cat='Binary') for i in range(len(profile.pair_f_hz))]
    epsilon = pulp.LpVariable('epsilon', lowBound=0)
    time_cost = [(f_max_hz - float(f)) / f_max_hz + (s_top_mps - float(s)) / s_top_mps
                 for f, s in zip(profile.pair_f_hz, profile.pair_s_max_mps)]
    problem += pulp.lpSum(c * x for c, x in zip(time_cost, choice)) + float(omega) * epsilon
    problem += pulp.lpSum(choice) == 1
    problem += pulp.lpSum(float(rd) * x for rd, x in zip(profile.pair_rd_m, choice)) <= float(rd_des_m)
    if not math.isinf(budget_j_per_m):
        problem += (pulp.lpSum(float(e) * x for e, x in zip(j_per_m, choice))
                    <= max(float(budget_j_per_m), 0.0) + epsilon)
    status = problem.solve(pulp.PULP_CBC_CMD(msg=False, gapRel=0.0, gapAbs=0.0))
    if pulp.LpStatus[status] != 'Optimal':
        raise RuntimeError('CBC did not find the optimum: %s' % pulp.LpStatus[status])
    chosen = [i for i, x in enumerate(choice) if x.value() is not None and x.value() > 0.5]
    if len(chosen) != 1:
        raise RuntimeError('CBC returned %d chosen pairs' % len(chosen))
    # epsilon has no value when it is in no constraint (E_bpm +inf) and omega is 0: it is then 0.
    epsilon_j_per_m = float(epsilon.value() or 0.0)
    objective = sum(c * float(x.value() or 0.0) for c, x in zip(time_cost, choice)) + float(omega) * epsilon_j_per_m
    return MilpSolution(chosen[0], objective, epsilon_j_per_m)
