"""The experiment grid: routes x RD_des x budgets x seeds, for each controller, in parallel.

Order of work (each step needs the one before):
1. per (route, RD_des, seed): EE's run, and the oracle's candidate pairs each driven once;
2. budgets per (route, RD_des): EE's mean energy over the seeds x each budget factor;
3. per (route, RD_des, budget, seed, controller other than EE): the controller's run, the first task
   after pecc_node starts;
4. with carry (pecc_evaluate --carry), the later tasks, as a robot lives them: per (route, seed) a
   warm-up PECC-cal task (route at the middle RD_des and budget, on a seed no grid drives), whose power
   ratio pecc_node would carry; then every controller that carries it (PECC-cal) runs each cell again as
   the next task, from that ratio (rows labelled e.g. 'PECC-cal later').
EE always runs (budgets and RTT are defined by it), whether or not it is among the controllers shown.

Every run depends only on its own (world, route, seed, settings, budget): the simulator is seeded by
(route, seed) and the controller is deterministic, so results do not depend on --jobs, on the executor
or on the order in which workers finish. Workers are local processes (multiprocessing, fork where
available) or the workers of a dask.distributed cluster (pecc_ros1.evaluation.cluster).

Worlds (pecc_ros1.evaluation.worlds): the same grid driven in several simulated robots with one profile;
every world gets its own EE runs, budgets and oracle. The runs of all worlds share one executor.
"""
import collections
import logging
import math
import multiprocessing
import os
import signal
import time
from typing import TYPE_CHECKING, Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

from pecc_ros1.evaluation import metrics
from pecc_ros1.evaluation.backend import SimBackend
from pecc_ros1.evaluation.oracle import dynamic_oracle_choice, oracle_choice, simulate_candidates
from pecc_ros1.evaluation.progress import ProgressBar
from pecc_ros1.evaluation.runner import DEFAULT_CONTROL_RATE_HZ, DEFAULT_RAIL_RATE_HZ, carried_power_ratio, run_task
from pecc_ros1.policy import Settings, carries_power_ratio
from pecc_ros1.profile import Profile

if TYPE_CHECKING:  # imported where used: dask only when a scheduler is given
    from pecc_ros1.evaluation.cluster import DaskExecutor

LOG = logging.getLogger(__name__)

CONTROLLER_MODES = ('ee', 'pecc0', 'pecc_delta', 'pecc_cal')
DEFAULT_ROUTES = ('PT', 'QU', 'RS')
DEFAULT_RD_DES_M = (0.25, 0.5, 0.75)
DEFAULT_SEEDS = 25
DEFAULT_DELTA_S = 10.0
EE_NOMINAL_BUDGET_J = 1e9  # EE ignores the budget; its EBU is computed afterwards for each budget
WARM_UP_SEED_OFFSET = 100000  # a cell's warm-up task drives its seed + this: a seed no grid drives
FIRST_TASK, LATER_TASK = 'first', 'later'


def controller_label(mode, delta_s=DEFAULT_DELTA_S, later=False):
    # type: (str, float, bool) -> str
    """The name a report shows: EE, PECC-0, PECC-10 (for delta 10 s), PECC-cal; 'PECC-cal later' for
    its later tasks (carry)."""
    if mode == 'pecc_delta':
        label = 'PECC-%g' % delta_s
    else:
        label = {'ee': 'EE', 'pecc0': 'PECC-0', 'pecc_cal': 'PECC-cal'}.get(mode, mode)
    return label + ' later' if later else label


class GridSpec(object):
    """What to run. Seeds are seed_offset, ..., seed_offset + seeds - 1."""

    def __init__(self, routes=DEFAULT_ROUTES, rd_des_m=DEFAULT_RD_DES_M, budget_factors=metrics.DEFAULT_BUDGET_FACTORS,
                 seeds=DEFAULT_SEEDS, seed_offset=0, controllers=CONTROLLER_MODES, delta_s=DEFAULT_DELTA_S,
                 omega=1.0, rail_rate_hz=DEFAULT_RAIL_RATE_HZ, control_rate_hz=DEFAULT_CONTROL_RATE_HZ,
                 carry=False):
        self.routes = tuple(routes)
        self.rd_des_m = tuple(float(value) for value in rd_des_m)
        self.budget_factors = tuple(float(value) for value in budget_factors)
        self.seeds = int(seeds)
        self.seed_offset = int(seed_offset)
        self.controllers = tuple(controllers)
        self.delta_s = float(delta_s)
        self.omega = float(omega)
        self.rail_rate_hz = float(rail_rate_hz)
        self.control_rate_hz = float(control_rate_hz)
        self.carry = bool(carry)
        self._check()

    def _check(self):
        for name in ('routes', 'rd_des_m', 'budget_factors', 'controllers'):
            values = getattr(self, name)
            if not values:
                raise ValueError('GridSpec.%s: at least one value is needed' % name)
            if len(set(values)) != len(values):
                raise ValueError('GridSpec.%s: repeated value in %s' % (name, list(values)))
        unknown = [mode for mode in self.controllers if mode not in CONTROLLER_MODES]
        if unknown:
            raise ValueError('unknown controller(s) %s; known: %s' % (', '.join(unknown), ', '.join(CONTROLLER_MODES)))
        if self.seeds < 1:
            raise ValueError('GridSpec.seeds: at least one seed, got %d' % self.seeds)
        for name in ('delta_s', 'rail_rate_hz', 'control_rate_hz'):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0.0):
                raise ValueError('GridSpec.%s must be a finite number > 0' % name)
        if any(not (math.isfinite(v) and v > 0.0) for v in self.rd_des_m + self.budget_factors):
            raise ValueError('GridSpec: RD_des values and budget factors must be finite and > 0')

    @property
    def seed_list(self):
        # type: () -> List[int]
        return list(range(self.seed_offset, self.seed_offset + self.seeds))

    @property
    def budget_levels(self):
        # type: () -> List[str]
        return metrics.budget_level_names(self.budget_factors)

    @property
    def modes_to_run(self):
        # type: () -> List[str]
        """EE first (always), then the other controllers asked for."""
        return ['ee'] + [mode for mode in self.controllers if mode != 'ee']

    @property
    def later_modes(self):
        # type: () -> List[str]
        """The controllers whose later tasks run (carry): those that carry a power ratio to the next task."""
        return [mode for mode in self.controllers if carries_power_ratio(mode)] if self.carry else []

    @property
    def labels(self):
        # type: () -> List[str]
        """Every controller's label in row order: first tasks (EE first), then later tasks."""
        return [self.label(mode) for mode in self.modes_to_run] + [self.label(mode, True) for mode in self.later_modes]

    def warm_up_setup(self):
        # type: () -> Tuple[float, str]
        """(RD_des, budget level) of the warm-up tasks: the middle ones."""
        return self.rd_des_m[len(self.rd_des_m) // 2], self.budget_levels[len(self.budget_levels) // 2]

    def settings(self, mode, rd_des_m):
        # type: (str, float) -> Settings
        return Settings(mode=mode, rd_des_m=rd_des_m, omega=self.omega, delta_s=self.delta_s)

    def label(self, mode, later=False):
        # type: (str, bool) -> str
        return controller_label(mode, self.delta_s, later)

    def as_dict(self):
        return collections.OrderedDict([
            ('routes', list(self.routes)), ('rd_des_m', list(self.rd_des_m)),
            ('budget_factors', list(self.budget_factors)), ('budget_levels', self.budget_levels),
            ('seeds', self.seed_list), ('controllers', list(self.controllers)), ('delta_s', self.delta_s),
            ('omega', self.omega), ('rail_rate_hz', self.rail_rate_hz), ('control_rate_hz', self.control_rate_hz),
            ('carry', self.carry)])


class GridResult(object):
    """rows: one dict per (controller, route, RD_des, budget, seed), see run_rows(); budgets_j:
    {(route, rd_des_m, level): J}; summary: {controller label: metrics.controller_summary};
    phase_wall_s: wall time of each step; world: the name of the simulated world the runs drove in,
    sim_overrides: its SimParams values that differ from the defaults ({} for the calibrated robot)."""

    def __init__(self, spec, rows, budgets_j, summary, phase_wall_s, profile_source, world=None, sim_overrides=None):
        self.spec = spec
        self.rows = rows
        self.budgets_j = budgets_j
        self.summary = summary
        self.phase_wall_s = phase_wall_s
        self.profile_source = profile_source
        self.world = world
        self.sim_overrides = dict(sim_overrides or {})
        self.partial = False  # interrupted (Ctrl-C): rows holds only the runs that finished

    @property
    def wall_time_s(self):
        # type: () -> float
        return sum(self.phase_wall_s.values())


# ---------------------------------------------------------------------------------------------- workers
_CONTEXT = {}  # type: Dict[str, Any]  # per worker process: the profile, the backends, the spec


def _init_worker(profile, backends, spec):
    """backends: {world name: backend}."""
    _CONTEXT['profile'] = profile
    _CONTEXT['backends'] = backends
    _CONTEXT['spec'] = spec


def _worker_context(world):
    # type: (str) -> Tuple[Profile, SimBackend, GridSpec]
    """This worker's profile, the backend of world and the spec."""
    return _CONTEXT['profile'], _CONTEXT['backends'][world], _CONTEXT['spec']


def _setup_unit(unit):
    # type: (Tuple[str, str, float, int]) -> Tuple[Tuple[str, str, float, int], object, list]
    """EE's run and the oracle's candidate runs of one (world, route, RD_des, seed)."""
    world, route, rd_des_m, seed = unit
    profile, backend, spec = _worker_context(world)
    ee = run_task(backend, route, seed, profile, spec.settings('ee', rd_des_m), EE_NOMINAL_BUDGET_J,
                  spec.rail_rate_hz, spec.control_rate_hz)
    return unit, ee, simulate_candidates(backend, route, seed, profile, rd_des_m)


def _controller_unit(unit, power_ratio_prior=1.0):
    # type: (Tuple[str, str, float, str, float, int, str], float) -> Tuple[tuple, object]
    """One controller run; power_ratio_prior: the one a previous task measured (1: the first after start)."""
    world, route, rd_des_m, _level, budget_j, seed, mode = unit
    profile, backend, spec = _worker_context(world)
    return unit, run_task(backend, route, seed, profile, spec.settings(mode, rd_des_m), budget_j,
                          spec.rail_rate_hz, spec.control_rate_hz, power_ratio_prior=power_ratio_prior)


def _later_unit(item):
    # type: (Tuple[tuple, float]) -> Tuple[tuple, object]
    """(unit, power ratio carried): the controller's run of unit as the task after the warm-up."""
    unit, power_ratio_prior = item
    return _controller_unit(unit, power_ratio_prior)


def warm_up_units(spec, world, budgets):
    # type: (GridSpec, str, Mapping[Tuple[str, float, str], float]) -> List[Tuple[str, str, float, float, int]]
    """The warm-up task of every (route, seed) cell of world: (world, route, RD_des, budget_j, seed)."""
    rd, level = spec.warm_up_setup()
    return [(world, route, rd, budgets[(route, rd, level)], seed) for route in spec.routes for seed in spec.seed_list]


def _warm_up_unit(unit):
    # type: (Tuple[str, str, float, float, int]) -> Tuple[tuple, float]
    """The power ratio pecc_node carries out of the cell's warm-up task (a first PECC-cal task)."""
    world, route, rd_des_m, budget_j, seed = unit
    profile, backend, spec = _worker_context(world)
    return unit, carried_power_ratio(backend, route, seed + WARM_UP_SEED_OFFSET, profile,
                                     spec.settings('pecc_cal', rd_des_m), budget_j, spec.rail_rate_hz,
                                     spec.control_rate_hz)


def carried_ratios(executor, spec, budgets, progress=None):
    # type: (Executor, GridSpec, Mapping[str, Mapping], Optional[ProgressBar]) -> Dict[Tuple[str, str, int], float]
    """{(world, route, seed): the power ratio its warm-up task carries}; budgets: {world: budgets_j}."""
    units = [unit for world in budgets for unit in warm_up_units(spec, world, budgets[world])]
    results = executor.map(_warm_up_unit, units, progress)
    return dict(((world, route, seed), ratio) for (world, route, _rd, _budget_j, seed), ratio in results)


def default_jobs():
    # type: () -> int
    return max(1, os.cpu_count() or 1)


class LocalExecutor(object):
    """map() over work units, in this process (jobs 1) or a process pool; results in unit order.
    initializer(*context) prepares each worker (as pecc_ros1.evaluation.cluster.DaskExecutor does)."""

    def __init__(self, jobs, initializer, context):
        self.jobs = max(1, int(jobs))
        self.initializer = initializer
        self.context = tuple(context)
        self.pool = None
        self.interrupted = False  # Ctrl-C stopped a map(): it returned what had finished

    def __enter__(self):
        if self.jobs > 1:
            try:
                mp = multiprocessing.get_context('fork')
            except ValueError:  # no fork on this platform
                mp = multiprocessing.get_context()
            self.pool = mp.Pool(self.jobs, initializer=_pool_worker_init, initargs=(self.initializer,) + self.context)
        else:
            self.initializer(*self.context)
        return self

    def __exit__(self, *exc):
        if self.pool is not None:
            self.pool.terminate() if exc[0] is not None else self.pool.close()
            self.pool.join()
            self.pool = None
        return False

    def set_context(self, context):
        """The worker context of the next map() calls (a pool is restarted with it)."""
        self.__exit__(None, None, None)
        self.context = tuple(context)
        self.__enter__()

    def map(self, function, units, progress=None):
        results = []
        chunk = max(1, min(8, len(units) // (4 * self.jobs) or 1))
        iterator = self.pool.imap(function, units, chunk) if self.pool is not None else map(function, units)
        try:
            for result in iterator:
                results.append(result)
                if progress is not None:
                    progress.update(len(results))
        except KeyboardInterrupt:  # Ctrl-C: stop the workers, keep what finished (in unit order)
            self.interrupted = True
            if self.pool is not None:
                self.pool.terminate()
        if progress is not None:
            progress.close()
        return results


def _pool_worker_init(initializer, *context):
    """A pool worker ignores SIGINT: Ctrl-C reaches the whole process group, and the parent stops the
    pool itself (a worker's KeyboardInterrupt would print a traceback per worker and hang the pool)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    initializer(*context)


def _progress(show, total, label):
    # type: (bool, int, str) -> Optional[ProgressBar]
    return ProgressBar(total, label) if show else None


Executor = Union[LocalExecutor, 'DaskExecutor']


def make_executor(context, jobs=None, scheduler=None):
    """The executor of the grid's runs: a dask.distributed cluster when scheduler is given (an address,
    or local:N for a LocalCluster of N workers), else local worker processes (jobs of them)."""
    if scheduler:
        from pecc_ros1.evaluation.cluster import DaskExecutor
        return DaskExecutor(scheduler, _init_worker, context)
    return LocalExecutor(default_jobs() if jobs is None else int(jobs), _init_worker, context)


# ---------------------------------------------------------------------------------------------- the grid
def run_grid(spec, profile, backend=None, jobs=None, progress=False, scheduler=None):
    # type: (GridSpec, Profile, Optional[SimBackend], Optional[int], bool, Optional[str]) -> GridResult
    """Run the whole grid of spec with profile on backend (default: the simulator); see the module doc."""
    backend = SimBackend() if backend is None else backend
    name = getattr(backend, 'world', None) or 'nominal'
    return run_worlds(spec, profile, collections.OrderedDict([(name, backend)]), jobs, progress, scheduler)[name]


def run_worlds(spec, profile, backends, jobs=None, progress=False, scheduler=None, executor=None):
    # type: (GridSpec, Profile, Mapping[str, SimBackend], Optional[int], bool, Optional[str], Optional[Executor]) -> Dict[str, GridResult]
    """The grid of spec in every world of backends ({name: backend}, in order): {name: GridResult}.
    executor: an executor already started (make_executor), kept open for the caller; else one of
    jobs local processes or on scheduler is started and closed here."""
    for backend in backends.values():
        _check_routes(spec, backend)
    context = (profile, dict(backends), spec)
    if executor is not None:
        executor.set_context(context)
        return _run_worlds(spec, profile, backends, progress, executor)
    with make_executor(context, jobs, scheduler) as started_executor:
        return _run_worlds(spec, profile, backends, progress, started_executor)


def _run_worlds(spec, profile, backends, progress, executor):
    walls = collections.OrderedDict()
    started = time.time()
    setup_units = [(world, route, rd, seed) for world in backends for route in spec.routes
                   for rd in spec.rd_des_m for seed in spec.seed_list]
    setup_results = executor.map(_setup_unit, setup_units, _progress(progress, len(setup_units), 'EE + oracle'))
    ee_runs = dict((unit, ee) for unit, ee, _ in setup_results)
    oracle_runs = dict((unit, runs) for unit, _, runs in setup_results)
    walls['ee_and_oracle'] = time.time() - started

    budgets = dict((world, _budgets(spec, world, ee_runs)) for world in backends)
    started = time.time()
    results = []  # type: List[Tuple[tuple, object]]
    units = []  # type: List[tuple]
    if not getattr(executor, 'interrupted', False):  # (an interrupted grid's budgets may lack cells)
        units = [(world, route, rd, level, budgets[world][(route, rd, level)], seed, mode)
                 for world in backends for route in spec.routes for rd in spec.rd_des_m
                 for level in spec.budget_levels for seed in spec.seed_list
                 for mode in spec.modes_to_run if mode != 'ee']
        results = executor.map(_controller_unit, units, _progress(progress, len(units), 'controllers'))
    runs = _runs_by_key(results)
    walls['controllers'] = time.time() - started
    ratios, later_runs = _later_tasks(spec, executor, budgets, units, progress, walls)
    by_world = _results(spec, profile, backends, budgets, ee_runs, oracle_runs, runs, walls, later_runs, ratios)
    for result in by_world.values():
        result.partial = bool(getattr(executor, 'interrupted', False))
    return by_world


def _runs_by_key(results):
    # type: (Sequence[Tuple[tuple, object]]) -> Dict[tuple, object]
    """{(world, route, rd, level, seed, mode): run} of a map over controller units."""
    return dict(((w, route, rd, level, seed, mode), run) for (w, route, rd, level, _b, seed, mode), run in results)


def _later_tasks(spec, executor, budgets, units, progress, walls):
    """With spec.carry: ({(world, route, seed): ratio carried}, the later tasks' runs by key); else ({}, {})."""
    if not spec.later_modes or getattr(executor, 'interrupted', False):
        return {}, {}
    started = time.time()
    cells = len(budgets) * len(spec.routes) * spec.seeds
    ratios = carried_ratios(executor, spec, budgets, _progress(progress, cells, 'warm-up tasks'))
    walls['warm_up'] = time.time() - started
    started = time.time()
    items = [(unit, ratios[(unit[0], unit[1], unit[5])]) for unit in units
             if unit[6] in spec.later_modes and (unit[0], unit[1], unit[5]) in ratios]
    results = [] if getattr(executor, 'interrupted', False) else executor.map(
        _later_unit, items, _progress(progress, len(items), 'later tasks'))
    walls['later_tasks'] = time.time() - started
    return ratios, _runs_by_key(results)


def _results(spec, profile, backends, budgets, ee_runs, oracle_runs, runs, walls, later_runs, ratios):
    """{world: GridResult}; one executor ran all worlds: each is charged its share of the wall time."""
    share = 1.0 / len(backends)
    results_by_world = collections.OrderedDict()
    for world, backend in backends.items():
        rows = run_rows(spec, budgets[world], _of_world(world, ee_runs), _of_world(world, oracle_runs),
                        _of_world(world, runs), _of_world(world, later_runs), _of_world(world, ratios))
        world_walls = collections.OrderedDict((phase, wall * share) for phase, wall in walls.items())
        results_by_world[world] = GridResult(spec, rows, budgets[world], metrics.summarize(rows, spec.labels),
                                             world_walls, profile.source, world, getattr(backend, 'overrides', None))
    return results_by_world


def _check_routes(spec, backend):
    if hasattr(backend, 'route_names'):
        unknown = [route for route in spec.routes if route not in backend.route_names()]
        if unknown:
            raise ValueError('unknown route(s) %s; known: %s' % (', '.join(unknown), ', '.join(backend.route_names())))


def _of_world(world, by_unit):
    # type: (str, Dict[tuple, object]) -> Dict[tuple, object]
    """The entries of one world, keyed without it."""
    return dict((unit[1:], value) for unit, value in by_unit.items() if unit[0] == world)


def _budgets(spec, world, ee_runs):
    ee_energy = collections.OrderedDict()
    for (route, rd, _seed), run in sorted(_of_world(world, ee_runs).items()):
        ee_energy.setdefault((route, rd), []).append(run.energy_j)
    return metrics.budgets_from_ee(ee_energy, spec.budget_factors)


def run_rows(spec, budgets, ee_runs, oracle_runs, runs, later_runs=None, ratios=None):
    # type: (GridSpec, Dict, Dict, Dict, Dict, Optional[Dict], Optional[Dict]) -> List[Dict]
    """One row per (route, RD_des, budget, seed, controller), EE included, in grid order; each seed's
    later tasks after its first ones (later_runs, keyed as runs; ratios: {(route, seed): the power ratio
    carried}). A run that did not finish (the grid was interrupted) has no row."""
    later_runs, ratios = later_runs or {}, ratios or {}
    tasks = [(mode, FIRST_TASK) for mode in spec.modes_to_run] + [(mode, LATER_TASK) for mode in spec.later_modes]
    rows = []
    factors = dict(zip(spec.budget_levels, spec.budget_factors))
    for route in spec.routes:
        for rd in spec.rd_des_m:
            for level in spec.budget_levels:
                budget_j = budgets.get((route, rd, level))
                for seed in spec.seed_list:
                    ee = ee_runs.get((route, rd, seed))
                    if budget_j is None or ee is None:
                        continue
                    candidates = oracle_runs[(route, rd, seed)]
                    best = oracle_choice(candidates, budget_j)
                    fastest = oracle_choice(candidates, math.inf)
                    dynamic = dynamic_oracle_choice(candidates, budget_j)
                    for mode, task in tasks:
                        later = task == LATER_TASK
                        driven = later_runs if later else runs
                        run = ee if mode == 'ee' else driven.get((route, rd, level, seed, mode))
                        if run is None:
                            continue
                        rows.append(_row(spec.label(mode, later), mode, run, ee, best, level, factors[level],
                                         budget_j, len(candidates)))
                        rows[-1].update(_limit_fields(run, best, fastest, dynamic, budget_j))
                        rows[-1].update([('task', task),
                                         ('power_ratio_prior', ratios.get((route, seed)) if later else 1.0)])
    return rows


def _limit_fields(run, best, fastest, dynamic, budget_j):
    """The fastest RD-feasible pair against the budget, and the dynamic oracle (NaN where infeasible)."""
    nan = math.nan
    return collections.OrderedDict([
        # The fastest RD-feasible pair fits the budget: the oracle's pair is that pair.
        ('fastest_fits', best is not None and best is fastest),
        ('fastest_ebu', metrics.ebu(fastest.energy_j, budget_j) if fastest else nan),
        ('dynamic_oracle_duration_s', dynamic.duration_s if dynamic else nan),
        ('dynamic_oracle_ebu', metrics.ebu(dynamic.energy_j, budget_j) if dynamic else nan),
        ('dynamic_oracle_time_ratio', run.duration_s / dynamic.duration_s if dynamic else nan),
    ])


def _row(label, mode, run, ee, best, level, factor, budget_j, candidates):
    nan = math.nan
    run_ebu = metrics.ebu(run.energy_j, budget_j)
    return collections.OrderedDict([
        ('controller', label), ('mode', mode), ('route', run.route), ('rd_des_m', run.rd_des_m),
        ('budget_level', level), ('budget_factor', factor), ('budget_j', budget_j), ('seed', run.seed),
        ('duration_s', run.duration_s), ('energy_j', run.energy_j), ('metered_energy_j', run.metered_energy_j),
        ('distance_m', run.distance_m), ('succeeded', run.succeeded), ('decisions', run.decisions),
        ('plans', run.plans), ('first_f_hz', run.first_f_hz), ('first_s_max_mps', run.first_s_max_mps),
        ('last_f_hz', run.last_f_hz), ('last_s_max_mps', run.last_s_max_mps),
        ('ee_duration_s', ee.duration_s), ('rtt', metrics.rtt(ee.duration_s, run.duration_s)),
        ('ebu', run_ebu), ('overrun', metrics.overrun(run_ebu)), ('feasible', best is not None),
        ('oracle_candidates', candidates),
        ('oracle_f_hz', best.f_hz if best else nan), ('oracle_s_max_mps', best.s_max_mps if best else nan),
        ('oracle_duration_s', best.duration_s if best else nan), ('oracle_energy_j', best.energy_j if best else nan),
        ('oracle_time_ratio', run.duration_s / best.duration_s if best else nan),
    ])
