"""pecc_node's private parameters, read once at start and checked, in one plain object; the profile they name.

Read through pecc_ros1.ros.params (the one reader of every node), with the ROS-free rules of
pecc_ros1.param_checks: a bad value stops the node at start with a ConfigError naming the parameter.
The tunables of cfg/PECC.cfg (mode, rd_des, budget, ...) are not here: dynamic_reconfigure hands them to
the node at start and at run time.
"""
import os
import re
from typing import List, Optional
from urllib.parse import urlparse

import rosgraph
import rospkg
import rospy

from pecc_ros1.battery import BUDGET_SOURCES
from pecc_ros1.controller import DEFAULT_MAX_BUDGET_J
from pecc_ros1.ledger_file import ledger_path_problem
from pecc_ros1.models.base import ModelError
from pecc_ros1.models.table import TableError, profile_from_models
from pecc_ros1.power_ratio_store import DEFAULT_MAX_AGE_S as DEFAULT_POWER_RATIO_MAX_AGE_S
from pecc_ros1.param_checks import (CPUFREQ_METHODS, FREQUENCY_BACKENDS, POSE_SOURCES, SOLVERS, TABLE_SPEED_PARAMS,
                                    ConfigError, check_choice, check_in_range, check_non_negative, check_positive,
                                    check_text, parse_nvpmodel_modes, parse_rails, parse_table_f_hz)
from pecc_ros1.profile import Profile, ProfileError
from pecc_ros1.ros import params
from pecc_ros1.ros.robot.pose_source import DEFAULT_POSE_TIMEOUT_S


class PeccConfig(object):
    """pecc_node's private parameters (docs/ros_api.md "pecc_node", Parameters), checked; read_config() builds it."""

    def __init__(self):
        self.profile_path = ''
        self.models_dir = ''
        self.table_f_hz = None  # type: Optional[List[float]]
        self.table_speeds_mps = []  # type: List[float]  # s_min, s_max, s_step of a table from ~models_dir
        self.rails = []  # type: list
        self.plan_topic = '/move_base/NavfnROS/plan'
        self.move_base_ns = '/move_base'
        self.global_frame = 'map'
        self.base_frame = 'base_link'
        self.pose_source = 'auto'
        self.pose_timeout_s = DEFAULT_POSE_TIMEOUT_S
        self.speed_server = '/move_base/DWAPlannerROS'
        self.speed_timeout_s = 2.0
        self.speed_retry_max_s = 10.0
        self.frequency_backend = 'none'
        self.cpufreq_root = '/sys/devices/system/cpu'
        self.cpufreq_method = 'userspace'
        self.nvpmodel_conf = '/etc/nvpmodel.conf'
        self.nvpmodel_command = 'nvpmodel'
        self.nvpmodel_modes = None  # type: Optional[dict]
        self.ledger_path = ''
        self.control_rate_hz = 5.0
        self.status_rate_hz = 2.0
        self.diagnostic_period_s = 1.0
        self.max_power_w = 2000.0
        # The rails' publishers connect a moment after this node subscribes: a rail never heard from is
        # flagged stale only after stale_after_s + this (and then charged from the start of metering).
        self.rail_first_sample_grace_s = 5.0
        self.shutdown_timeout_s = 5.0
        self.solver = 'exact'
        self.s_max_ceiling_mps = 0.0
        self.speed_limit_topic = '/latency_monitor/speed_cap_mps'
        self.plan_goal_tolerance_m = 1.0  # a plan is the task's when it ends this near the goal
        self.move_base_timeout_s = 5.0  # move_base's status silent this long during a task: it is gone
        self.state_path = ''  # what the actuators found, kept until restored (actuators.state); '' = none
        # The power ratio kept in the state file is started from while younger than this (power_ratio_store).
        self.power_ratio_max_age_s = DEFAULT_POWER_RATIO_MAX_AGE_S
        self.cal_margin = 0.0
        self.max_budget_j = DEFAULT_MAX_BUDGET_J  # a larger budget on ~budget / ~set_budget is refused
        # ~estimate (ros.robot.estimate_service): move_base's planner, its deadline, the task's own goal.
        self.make_plan_service = '/move_base/make_plan'
        self.make_plan_timeout_s = 2.0
        self.estimate_goal_tolerance_m = 0.5
        # Budgets from the battery (ros.robot.battery_source).
        self.battery_topic = ''
        self.budget_source = 'tunable'
        self.battery_reserve_wh = 0.0
        self.battery_reserve_fraction = 0.0
        self.tasks_per_charge = 1.0
        self.battery_timeout_s = 30.0


def read_config():
    # type: () -> PeccConfig
    """Every private parameter of pecc_node, checked; ConfigError naming the first bad one."""
    config = PeccConfig()
    _read_profile_parameters(config)
    _read_topics_and_frames(config)
    _read_actuator_parameters(config)
    _read_loop_parameters(config)
    _read_fleet_parameters(config)
    return config


def _read_profile_parameters(config):
    # type: (PeccConfig) -> None
    """~profile (a CSV) or ~models_dir (the table is built at start), exactly one of them."""
    config.profile_path = params.get('profile', '', check_text)
    config.models_dir = params.get('models_dir', '', check_text)
    if bool(config.profile_path) == bool(config.models_dir):
        raise ConfigError('~profile: the path of the profile CSV (f_hz,s_max,power_w,rd_m) is required, or '
                          'instead ~models_dir: the directory train_models saved the models in (one of the '
                          'two, got %r and %r)' % (config.profile_path, config.models_dir))
    config.table_f_hz = params.get('table_f_hz', None, parse_table_f_hz)
    config.table_speeds_mps = [params.get(name.lstrip('~'), default, check_positive)
                               for name, default in TABLE_SPEED_PARAMS]
    config.s_max_ceiling_mps = params.get('s_max_ceiling_mps', 0.0, check_non_negative)


def _read_topics_and_frames(config):
    # type: (PeccConfig) -> None
    config.rails = params.get('rails', None, parse_rails)
    config.plan_topic = params.get('plan_topic', config.plan_topic)
    config.move_base_ns = params.get('move_base_ns', config.move_base_ns, check_text).rstrip('/')
    config.global_frame = params.get('global_frame', config.global_frame)
    config.base_frame = params.get('base_frame', config.base_frame)
    config.pose_source = params.get('pose_source', 'auto', check_choice, choices=POSE_SOURCES)
    config.pose_timeout_s = params.get('pose_timeout_s', DEFAULT_POSE_TIMEOUT_S, check_positive)
    config.speed_limit_topic = params.get('speed_limit_topic', config.speed_limit_topic, check_text)
    config.plan_goal_tolerance_m = params.get('plan_goal_tolerance_m', 1.0, check_positive)
    config.move_base_timeout_s = params.get('move_base_timeout_s', 5.0, check_positive)


def _read_actuator_parameters(config):
    # type: (PeccConfig) -> None
    config.speed_server = params.get('speed_server', config.speed_server)
    config.speed_timeout_s = params.get('speed_timeout_s', 2.0, check_positive)
    config.speed_retry_max_s = params.get('speed_retry_max_s', 10.0, check_positive)
    config.frequency_backend = params.get('frequency_backend', 'none', check_choice, choices=FREQUENCY_BACKENDS)
    config.cpufreq_root = params.get('cpufreq_root', config.cpufreq_root)
    config.cpufreq_method = params.get('cpufreq_method', 'userspace', check_choice, choices=CPUFREQ_METHODS)
    config.nvpmodel_conf = params.get('nvpmodel_conf', config.nvpmodel_conf)
    config.nvpmodel_command = params.get('nvpmodel_command', config.nvpmodel_command)
    config.nvpmodel_modes = params.get('nvpmodel_modes', None, parse_nvpmodel_modes)
    config.shutdown_timeout_s = params.get('shutdown_timeout_s', 5.0, check_positive)


def _read_loop_parameters(config):
    # type: (PeccConfig) -> None
    default_ledger = os.path.join(rospkg.get_ros_home(), 'pecc_ledger.jsonl')
    config.ledger_path = params.get('ledger_path', default_ledger, check_text)
    config.state_path = params.get('state_path', default_state_path(), check_text)
    config.power_ratio_max_age_s = params.get('power_ratio_max_age_s', DEFAULT_POWER_RATIO_MAX_AGE_S,
                                              check_non_negative)
    problem = ledger_path_problem(config.ledger_path) if config.ledger_path else None
    if problem:
        raise ConfigError('~ledger_path %s: %s' % (config.ledger_path, problem))
    config.control_rate_hz = params.get('control_rate_hz', 5.0, check_positive)
    config.status_rate_hz = params.get('status_rate_hz', 2.0, check_positive)
    config.diagnostic_period_s = params.get('diagnostic_period', 1.0, check_positive)
    config.max_power_w = params.get('max_power_w', 2000.0, check_positive)
    config.rail_first_sample_grace_s = params.get('rail_first_sample_grace_s', 5.0, check_non_negative)
    config.solver = params.get('solver', 'exact', check_choice, choices=SOLVERS)
    config.cal_margin = params.get('cal_margin', 0.0, check_in_range, low=0.0, high=1.0, high_open=True,
                                   meaning='a fraction of the budget')
    config.max_budget_j = params.get('max_budget_j', DEFAULT_MAX_BUDGET_J, check_positive)


def _read_fleet_parameters(config):
    # type: (PeccConfig) -> None
    """~estimate's and the battery's parameters (docs/fleet.md)."""
    config.make_plan_service = params.get('make_plan_service', config.move_base_ns + '/make_plan', check_text)
    config.make_plan_timeout_s = params.get('make_plan_timeout_s', 2.0, check_positive)
    config.estimate_goal_tolerance_m = params.get('estimate_goal_tolerance_m', 0.5, check_positive)
    config.battery_topic = params.get('battery_topic', '', check_text)
    config.budget_source = params.get('budget_source', 'tunable', check_choice, choices=BUDGET_SOURCES)
    if config.budget_source == 'battery' and not config.battery_topic:
        raise ConfigError('~budget_source battery needs ~battery_topic (a sensor_msgs/BatteryState topic)')
    config.battery_reserve_wh = params.get('battery_reserve_wh', 0.0, check_non_negative)
    config.battery_reserve_fraction = params.get('battery_reserve_fraction', 0.0, check_in_range, low=0.0, high=1.0,
                                                 high_open=True, meaning='a fraction of the full pack')
    config.tasks_per_charge = params.get('tasks_per_charge', 1.0, check_in_range, low=1.0, high=1e6,
                                         meaning='tasks sharing what the battery holds')
    config.battery_timeout_s = params.get('battery_timeout_s', 30.0, check_positive)


def default_state_path():
    # type: () -> str
    """ROS_HOME/pecc_state_<master host>_<port>.json: one robot, one master, one file; and two graphs on
    one machine (tests, each with its master) do not restore each other's values."""
    uri = urlparse(rosgraph.get_master_uri())
    tag = re.sub(r'[^A-Za-z0-9.-]', '_', '%s_%s' % (uri.hostname or 'localhost', uri.port or 11311))
    return os.path.join(rospkg.get_ros_home(), 'pecc_state_%s.json' % tag)


def load_profile(config):
    # type: (PeccConfig) -> Profile
    """The profile of ~profile or ~models_dir, without the speeds above ~s_max_ceiling_mps;
    ProfileError / ConfigError: the node refuses to start."""
    profile = _profile_from_models(config) if config.models_dir else Profile.from_csv(config.profile_path)
    if not config.s_max_ceiling_mps:
        return profile
    try:
        restricted = profile.restricted(config.s_max_ceiling_mps)
    except ProfileError as error:
        raise ConfigError('~s_max_ceiling_mps %g m/s leaves no pair of the profile: %s'
                          % (config.s_max_ceiling_mps, error))
    rospy.loginfo('~s_max_ceiling_mps: speeds above %.3f m/s left out of the profile (%d of %d pairs kept)',
                  config.s_max_ceiling_mps, restricted.pair_count, profile.pair_count)
    return restricted


def _profile_from_models(config):
    # type: (PeccConfig) -> Profile
    """The table over ~table_f_hz (default: the robot's cpufreq frequencies within the models' profiled
    range) x ~table_s_min_mps..~table_s_max_mps, built with numpy from the models in ~models_dir."""
    s_min_mps, s_max_mps, s_step_mps = config.table_speeds_mps
    try:
        profile = profile_from_models(config.models_dir, config.table_f_hz, cpufreq_root=config.cpufreq_root,
                                      s_min_mps=s_min_mps, s_max_mps=s_max_mps, s_step_mps=s_step_mps,
                                      tool='pecc_node', speed_options=[name for name, _ in TABLE_SPEED_PARAMS],
                                      f_advice='set ~table_f_hz (or ~cpufreq_root)')
    except (ModelError, TableError) as error:
        raise ConfigError('~models_dir: %s' % error)
    rospy.loginfo('~models_dir: table built from %s: %d frequencies %.4g..%.4g GHz x %d speeds %g..%g m/s',
                  config.models_dir, profile.f_hz.size, profile.f_hz[0] / 1e9, profile.f_hz[-1] / 1e9,
                  profile.s_max_mps.size, profile.s_max_mps[0], profile.s_max_mps[-1])
    return profile
