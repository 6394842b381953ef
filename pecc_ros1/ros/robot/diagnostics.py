"""pecc_node's /diagnostics: one diagnostic_updater task per part of the node, published at its own period.

Each task reads the node's state under its lock and says what is applied and confirmed: the rails and
their counters, plan and pose, the DWA speed cap, the CPU frequency, the energy budget and the control
loop's exceptions. PeccDiagnostics.maybe_publish() is called from the status timer; it does not use
Updater.update(), which asks the parameter server for ~diagnostic_period at every call when it is not
set (most of the node's idle cost) and stalls after a clock jump back.
"""
import math
from typing import Optional

import rospy
from diagnostic_msgs.msg import DiagnosticStatus
from diagnostic_updater import Updater

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR


class PeccDiagnostics(object):
    """The diagnostic tasks of a PeccNode (its lock, controller, actuators, pose source and config)."""

    def __init__(self, node):
        self.node = node
        self._last_s = None  # type: Optional[float]
        self.updater = Updater()
        self.updater.setHardwareID('pecc')
        self.updater.add('Power rails', self.diagnose_rails)
        self.updater.add('Plan and pose', self.diagnose_inputs)
        self.updater.add('Speed actuator (DWA)', self.diagnose_speed)
        self.updater.add('Frequency actuator', self.diagnose_frequency)
        self.updater.add('Energy budget', self.diagnose_budget)
        self.updater.add('Control loop', self.diagnose_loop)
        self.updater.add('Ledger', self.diagnose_ledger)

    def maybe_publish(self, now_s):
        # type: (float) -> None
        """Publish when ~diagnostic_period has passed since the last time (or the clock went back)."""
        config = self.node.config
        elapsed_s = None if self._last_s is None else now_s - self._last_s
        # Half a tick of slack, so that a 1 s period on 2 Hz ticks is 1 s, not 1.5 s.
        if elapsed_s is None or elapsed_s < 0.0 or \
                elapsed_s >= config.diagnostic_period_s - 0.5 / config.status_rate_hz:
            self._last_s = now_s
            self.updater.force_update()

    def diagnose_ledger(self, stat):
        ledger = self.node.ledger
        if ledger is None:
            stat.summary(OK, 'no ledger (~ledger_path empty)')
            return stat
        state = ledger.state()
        if state['failing']:
            stat.summary(ERROR, 'ledger not written: %d task(s) pending (%s)' % (state['pending'], state['error']))
        elif state['refused']:
            stat.summary(ERROR, 'ledger: %d task(s) refused, the queue was full' % state['refused'])
        else:
            stat.summary(OK, '%d task(s) written to %s' % (state['written'], ledger.path))
        stat.add('path', ledger.path)
        for key in ('written', 'pending', 'refused'):
            stat.add(key, state[key])
        return stat

    def diagnose_loop(self, stat):
        node = self.node
        with node.lock:
            mode = node.controller.settings.mode
            finished = node.controller.finished_tasks
            power_ratio = node.controller.power_ratio_prior
            task = node.controller.task
            so_far = node.controller.power_ratio_so_far()
        if node.loop_errors:
            stat.summary(ERROR, '%d exception(s) in the loops, last: %s' % (node.loop_errors, node.last_loop_error))
        else:
            stat.summary(OK, 'mode %s' % mode)
        stat.add('mode', mode)
        stat.add('tasks finished', finished)
        stat.add('power / profile, carried to the next task', '%.4f' % power_ratio)
        stat.add('power / profile, the task in progress started from',
                 '%.4f' % task.power_ratio_prior if task is not None else '')
        stat.add('power / profile, measured by the task in progress', '%.4f over %.1f s' % so_far if so_far else '')
        stat.add('loop exceptions', node.loop_errors)
        return stat

    def diagnose_rails(self, stat):
        node = self.node
        with node.lock:
            node.drain_rails()
            meter = node.controller.meter
            stale, never = meter.stale_rails(), meter.never_seen_rails()
            counters = meter.counters()
            clock_resets = meter.clock_resets
            powers = {name: state.last_power_w for name, state in meter.rails.items()}
            total_w = node.controller.status(rospy.get_time())['power_w']
        if stale:
            # A rail never heard from for stale_after_s is stale too (estimated, flagged): say which.
            named = ['%s (nothing received since start)' % name if name in never else name for name in stale]
            stat.summary(WARN, 'stale, power estimated from the profile: %s' % ', '.join(named))
        elif never:
            stat.summary(WARN, 'no data yet from: %s' % ', '.join(never))
        else:
            stat.summary(OK, '%d rail(s) fresh, %.2f W' % (len(powers), total_w))
        stat.add('total power [W]', '%.3f' % total_w)
        stat.add('clock resets', clock_resets)
        for name in sorted(counters):
            counts = counters[name]
            stat.add('%s power [W]' % name, '%.3f' % powers[name])
            stat.add('%s samples' % name, counts['samples'])
            stat.add('%s dropped invalid' % name, counts['dropped_invalid'])
            stat.add('%s dropped out of order' % name, counts['dropped_out_of_order'])
            stat.add('%s dropped ahead of the clock' % name, counts['dropped_ahead'])
            stat.add('%s stale periods' % name, counts['stale_periods'])
        return stat

    def diagnose_inputs(self, stat):
        node, config = self.node, self.node.config
        with node.lock:
            has_plan = node.controller.plan.has_plan
            pose = node.controller.last_pose
            remaining_m = node.controller.remaining_distance_m
            task_active = node.controller.task_active
        lost = node.pose.lost
        no_pose = 'no pose'
        if lost is not None:
            no_pose = 'pose lost (the newest, from %s, is %.1f s old; ~pose_timeout_s %.1f s)' % (
                lost[1], lost[0], config.pose_timeout_s)
        missing = [what for what, ok in (('no plan', has_plan), (no_pose, pose is not None)) if not ok]
        if task_active and missing:
            stat.summary(WARN, '%s: holding the current pair' % ' and '.join(missing))
        else:
            stat.summary(OK, 'd_r %s' % ('unknown' if remaining_m is None else '%.2f m' % remaining_m))
        stat.add('plan topic', config.plan_topic)
        stat.add('pose source', node.pose.in_use or 'none yet (%s)' % config.pose_source)
        stat.add('pose timeout [s]', '%.3f' % config.pose_timeout_s)
        if lost is not None:
            stat.add('pose age [s]', '%.3f' % lost[0])
        if node.pose.tf_error:
            stat.add('tf', node.pose.tf_error)
        stat.add('remaining distance [m]', 'unknown' if remaining_m is None else '%.3f' % remaining_m)
        stat.add('plans ignored (not for the task)', node.plans_ignored)
        if node.last_plan_ignored:
            stat.add('last plan ignored', node.last_plan_ignored)
        stat.add('plan repeats skipped', node.plan_repeats)
        return stat

    def diagnose_speed(self, stat):
        node = self.node
        state = node.speed.state()
        if state['error']:
            stat.summary(ERROR, 'DWA not answering for %.0f s: %s unreachable, retrying with back-off: %s'
                         % (state['unanswered_s'] or 0.0, state['server'], state['error']))
        elif state['limit_mps'] is not None:
            chosen = state['requested_cap_mps']
            stat.summary(WARN, 'RD guard engaged: cap limited to %.3f m/s (PECC chose %s)' % (
                state['limit_mps'], 'no cap' if chosen is None else '%.3f m/s' % chosen))
        elif state['overridden']:
            stat.summary(WARN, 'cap changed behind PECC\'s back: %s (%d times so far); not fought, it stays until '
                         'PECC writes the cap again' % (state['last_override'], state['overrides']))
        elif state['applied_cap_mps'] is not None:
            stat.summary(OK, 'cap %.3f m/s on %s' % (state['applied_cap_mps'], state['server']))
        elif not state['connected']:
            stat.summary(WARN, 'connecting to %s' % state['server'])
        else:
            stat.summary(OK, 'connected to %s, values found at start in force' % state['server'])
        for key in ('connected', 'requested_cap_mps', 'applied_cap_mps', 'confirmed_cap_mps', 'writes',
                    'abandoned_calls', 'overrides'):
            stat.add(key, state[key])
        limit_mps = node.speed_limit_mps
        stat.add('rd guard limit [m/s]', 'released' if limit_mps is None else '%.3f' % limit_mps)
        stat.add('rd guard limits dropped', node.speed_limits_dropped)
        for key, value in sorted((state['server_values'] or {}).items()):
            stat.add('server %s' % key, '%.3f' % value)
        return stat

    def diagnose_frequency(self, stat):
        state = self.node.frequency.state()
        recovered = '; %s' % state['last_recovery'] if state['last_recovery'] else ''
        if state['error']:
            retried = ', the write tried again every control period' if self.node.frequency.enabled else ''
            stat.summary(ERROR, '%s (speed-only control%s)' % (state['error'], retried))
        elif state['backend'] == 'none':
            stat.summary(OK, 'backend none: frequencies are decided and published only')
        elif state['applied_f_hz'] is not None:
            stat.summary(OK, '%s applied (%s)%s%s' % (_applied(state), state['backend'], _running(state), recovered))
        else:
            stat.summary(OK, 'settings found at start in force (%s)%s%s' % (state['backend'], _running(state),
                                                                           recovered))
        for key in ('backend', 'requested_f_hz', 'applied_f_hz', 'writes', 'restores', 'faults'):
            stat.add(key, state[key])
        for key, value in sorted(state.get('backend_fields', {}).items()):
            stat.add(key, value)
        if state.get('backend_status'):   # the mode (nvpmodel), the cores online, the measured frequency
            stat.add('running', state['backend_status'])
        for warning in getattr(self.node, 'platform_warnings', ()):
            stat.mergeSummary(WARN, warning)
        return stat

    def diagnose_budget(self, stat):
        node = self.node
        with node.lock:
            node.drain_rails()
            status = node.controller.status(rospy.get_time())
            shortfall = node.controller.budget_shortfall(status['forecast_ebu'])
        ebu = status['forecast_ebu']
        reserve = ''
        if status['reserve_needed']:
            reserve = '; the decision needed %.3f J/m beyond its planning budget per metre' % status['epsilon_j_per_m']
        if not status['task_active']:
            stat.summary(OK, 'no task')
        elif shortfall is not None:
            stat.summary(WARN, 'budget insufficient: %s%s' % (shortfall, reserve))
        elif status['rd_infeasible']:
            stat.summary(WARN, 'no pair meets rd_des: the smallest-RD pair is used')
        elif math.isfinite(ebu):
            stat.summary(OK, 'on track: forecast EBU %.3f%s' % (ebu, reserve))
        else:
            stat.summary(OK, 'forecast not known yet%s' % reserve)
        for key in ('task_id', 'budget_j', 'energy_consumed_j', 'remaining_distance_m',
                    'predicted_energy_at_arrival_j', 'forecast_ebu', 'reserve_needed', 'epsilon_j_per_m'):
            stat.add(key, status[key])
        return stat


def _applied(state):
    # type: (dict) -> str
    """'1.42 GHz' (cpufreq pins it), 'cap 1.42 GHz' (nvpmodel: the mode's cap, a limit)."""
    text = '%.4g GHz' % (state['applied_f_hz'] / 1e9)
    return 'cap ' + text if state['backend'] == 'nvpmodel' else text


def _running(state):
    # type: (dict) -> str
    """', mode MODE_15W (2), 4 cores online, running 1.19 GHz measured' from the backend's status."""
    fields = state.get('backend_fields') or {}
    parts = []
    if fields.get('mode'):
        parts.append('mode %s (%s)' % (fields['mode'], fields.get('mode_id')))
    if fields.get('cores_online') is not None:
        parts.append('%d cores online' % fields['cores_online'])
    if fields.get('cur_freq_hz') is not None:
        parts.append('running %.4g GHz measured' % (fields['cur_freq_hz'] / 1e9))
    return ''.join(', ' + part for part in parts)
