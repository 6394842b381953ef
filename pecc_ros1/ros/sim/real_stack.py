"""sim_agr under the real move_base (`~move_base real`): the simulated AGR as the robot move_base drives.

The navigation stack is the real one (built from source: ./dev.sh nav; launch/move_base.launch): it
plans on /map, senses on /scan and /odom and commands /cmd_vel. sim_agr is only the robot and its world
(pecc_ros1.sim.cmd_vel_session): each command takes effect one e2e latency after its arrival, the
latency the model gives for the CPU frequency (the cpufreq tree) and the local planner's speed cap (read
from its dynamic_reconfigure server's parameter_updates), so a slow CPU reacts late as on the robot.

ROS API (in addition to what sim_agr publishes in either mode: /clock, /odom, /tf, the rails, the battery,
~true_energy_j, ~last_task, the cpufreq tree)
  Subscribed  /cmd_vel (geometry_msgs/Twist); <~dwa_namespace>/parameter_updates
              (dynamic_reconfigure/Config: max_vel_x, and max_vel_trans where the planner has it);
              /move_base/goal (MoveBaseActionGoal) and /move_base/result (MoveBaseActionResult): a task
              is what move_base was given, from its goal to its result; its global costmap
              (<move_base>/global_costmap/costmap and costmap_updates), to see the static map back
              after a reset
  Published   /map (nav_msgs/OccupancyGrid, latched; again when a reset brings another seed's world);
              /scan (sensor_msgs/LaserScan, ~scan_beams over a full turn at ~scan_rate_hz, ray-cast
              against the walls, the map's obstacles and the seed's unknown ones)
  Services    ~reset (std_srvs/Trigger): the robot back at the route's start, standing, ~seed read
              again; it answers once odom and tf have shown the new pose for RESET_SETTLE_S of sim time,
              after move_base's clear_costmaps (~clear_costmaps_service) so that the next run
              does not start out knowing the last one's obstacles, and once the global costmap holds
              the static map again (clear_costmaps empties every layer, the static one included, until
              it has the map anew: a goal sent before would be planned straight through the walls)
  Parameters  ~corridor_half_width_m (1.5), ~map_resolution_m (0.1), ~blocked_at_m (-1: none; an arc
              along the route where a wall blocks the corridor with no way around), ~scan_rate_hz (10),
              ~scan_beams (360), ~scan_range_max_m (12), ~cmd_vel_topic (/cmd_vel)
"""
import threading
import time
from typing import Optional

import rospy
from dynamic_reconfigure.msg import Config
from geometry_msgs.msg import Twist
from map_msgs.msg import OccupancyGridUpdate
from move_base_msgs.msg import MoveBaseActionGoal, MoveBaseActionResult
from nav_msgs.msg import OccupancyGrid
from std_msgs.msg import Float64
from std_srvs.srv import Empty, Trigger, TriggerResponse

from pecc_ros1.param_checks import ConfigError, check_int, check_positive, check_text
from pecc_ros1.ros import params
from pecc_ros1.ros.sim.sim_robot import LOG_THROTTLE_S, SimRobotNode, _Schedule, yaw_quaternion
from pecc_ros1.ros.sim.sim_battery import SimBattery
from pecc_ros1.sim.cmd_vel_session import CmdVelSession
from pecc_ros1.sim.lidar import beam_angles_rad
from pecc_ros1.sim.world import DEFAULT_CORRIDOR_HALF_WIDTH_M, DEFAULT_RESOLUTION_M
from pecc_ros1.testing import fake_sysfs

# actionlib_msgs/GoalStatus codes as move_base ends a goal
RESULT_OUTCOMES = {2: 'preempted', 3: 'succeeded', 4: 'aborted', 5: 'rejected', 8: 'recalled'}
CAP_PARAMETERS = ('max_vel_x', 'max_vel_trans')   # DWA bounds its speed by both; TrajectoryPlanner has the first
CLEAR_COSTMAPS_WAIT_S = 5.0
RESET_SETTLE_S = 0.5          # sim time the new pose is on odom and tf before ~reset answers
STATIC_MAP_WAIT_S = 10.0      # wall time ~reset waits for the static map back in the global costmap
LETHAL = 100                  # costmap_2d's LETHAL_OBSTACLE as published on an OccupancyGrid (a wall)


class RealStackAgrNode(SimRobotNode):
    """sim_agr with the real move_base driving it."""

    def __init__(self):
        SimRobotNode.__init__(self)
        self.scan_beams = params.get('scan_beams', 360, check_int)
        self.scan_range_max_m = params.get('scan_range_max_m', 12.0, check_positive)
        self.scan_rate_hz = params.get('scan_rate_hz', 10.0, check_positive)
        self.clear_costmaps_service = params.get('clear_costmaps_service',
                                                 '/%s/clear_costmaps' % self.action_name.strip('/'), check_text)
        blocked_at_m = params.get('blocked_at_m', -1.0)
        self.session = CmdVelSession(
            self.route, self.seed, f_hz=fake_sysfs.effective_frequency_hz(self.cpu_root),
            obstacle_count=self.obstacle_count,
            corridor_half_width_m=params.get('corridor_half_width_m', DEFAULT_CORRIDOR_HALF_WIDTH_M, check_positive),
            resolution_m=params.get('map_resolution_m', DEFAULT_RESOLUTION_M, check_positive),
            blocked_at_m=None if blocked_at_m < 0.0 else float(blocked_at_m))
        self._scan_angles = beam_angles_rad(self.scan_beams)
        self._make_publishers()
        self.map_pub = rospy.Publisher('/map', OccupancyGrid, queue_size=1, latch=True)
        self._publish_map()
        self.battery = SimBattery(self.session)
        self._cap_values = {}  # type: dict
        action = '/' + self.action_name.strip('/')
        rospy.Subscriber(params.get('cmd_vel_topic', '/cmd_vel', check_text), Twist, self._on_cmd_vel)
        rospy.Subscriber(self.dwa_namespace.rstrip('/') + '/parameter_updates', Config, self._on_planner_config)
        rospy.Subscriber(action + '/goal', MoveBaseActionGoal, self._on_goal)
        rospy.Subscriber(action + '/result', MoveBaseActionResult, self._on_result)
        self._static_map_seen = threading.Condition()
        self._static_map_count = 0   # global costmap messages that held the whole map with its walls
        rospy.Subscriber(action + '/global_costmap/costmap', OccupancyGrid, self._on_global_costmap)
        rospy.Subscriber(action + '/global_costmap/costmap_updates', OccupancyGridUpdate, self._on_global_costmap)
        self.reset_service = rospy.Service('~reset', Trigger, self._on_reset)
        self._start_clock_schedules()
        self._schedules['scan'] = _Schedule(self.scan_rate_hz)
        rospy.loginfo('sim_agr: under the real move_base; route %s, seed %d (%d unknown obstacle(s)), speed-up '
                      '%.1f, map %d x %d cells of %.2f m, cpufreq tree %s (%.4g GHz), speed cap from %s',
                      self.route, self.seed, len(self.session.world.course.unknown), self.speedup,
                      self.session.world.width_cells, self.session.world.height_cells,
                      self.session.world.resolution_m, self.cpu_root, self.session.f_hz / 1e9, self.dwa_namespace)

    # ------------------------------------------------------------------ callbacks (other threads)
    def _on_cmd_vel(self, twist):
        with self._lock:
            try:
                self.session.command(twist.linear.x, twist.angular.z)
            except ValueError as error:
                rospy.logwarn_throttle(LOG_THROTTLE_S, 'sim_agr: /cmd_vel ignored: %s' % error)

    def _on_planner_config(self, config):
        values = dict((item.name, item.value) for item in config.doubles if item.name in CAP_PARAMETERS)
        if not values:
            return
        self._cap_values.update(values)
        cap_mps = min(self._cap_values.values())
        if cap_mps <= 0.0:
            return
        with self._lock:
            before = self.session.s_max_mps
            self.session.set_speed_cap(cap_mps)
        if abs(before - cap_mps) > 1e-9:
            rospy.loginfo('sim_agr: speed cap %.3f m/s (%s)', cap_mps,
                          ', '.join('%s %.3f' % item for item in sorted(self._cap_values.items())))

    def _on_goal(self, message):
        with self._lock:
            replaced = self.session.start_task(message.goal_id.id)
        self._task_finished(replaced)

    def _on_result(self, message):
        outcome = RESULT_OUTCOMES.get(message.status.status, 'status %d' % message.status.status)
        with self._lock:
            if self.session.task_id != message.status.goal_id.id:
                return
            summary = self.session.end_task(outcome)
        self._task_finished(summary)

    def _on_global_costmap(self, message):
        # A full grid (OccupancyGrid) or an update (OccupancyGridUpdate) that spans the whole map and holds
        # walls: the static layer's map is in the global costmap.
        size = (message.info.width, message.info.height) if hasattr(message, 'info') else (message.width,
                                                                                           message.height)
        world = self.session.world
        if size == (world.width_cells, world.height_cells) and LETHAL in message.data:
            with self._static_map_seen:
                self._static_map_count += 1
                self._static_map_seen.notify_all()

    def _on_reset(self, _request):
        try:
            seed = params.get('seed', self.session.seed, check_int)
        except ConfigError as error:
            return TriggerResponse(False, '~seed: %s' % error)
        with self._lock:
            new_world = seed != self.session.seed
            message = self.session.reset(seed)
            reset_s = self.session.time_s
        if new_world:
            self._publish_map()
        # A goal sent at once would meet a move_base that still has the robot where it was (tf), and may
        # find it arrived: the reply waits until odom and tf have shown the new pose for a while.
        while self.session.time_s < reset_s + RESET_SETTLE_S and not rospy.is_shutdown():
            time.sleep(0.01)
        with self._static_map_seen:
            seen_before = self._static_map_count
        failure = self._clear_costmaps()
        cleared = ('costmaps not cleared (%s: %s)' % (self.clear_costmaps_service, failure) if failure
                   else 'costmaps cleared' + self._wait_for_static_map(seen_before))
        rospy.loginfo('sim_agr: reset: %s; %s', message, cleared)
        return TriggerResponse(True, '%s; %s' % (message, cleared))

    def _clear_costmaps(self):
        # type: () -> Optional[Exception]
        """Calls move_base's clear_costmaps: None, or the error."""
        try:
            rospy.wait_for_service(self.clear_costmaps_service, CLEAR_COSTMAPS_WAIT_S)
            rospy.ServiceProxy(self.clear_costmaps_service, Empty)()
        except (rospy.ROSException, rospy.ServiceException) as error:
            return error
        return None

    def _wait_for_static_map(self, seen_before):
        # type: (int) -> str
        start = time.time()
        with self._static_map_seen:
            while self._static_map_count == seen_before and not rospy.is_shutdown():
                left_s = STATIC_MAP_WAIT_S - (time.time() - start)
                if left_s <= 0.0:
                    rospy.logwarn('sim_agr: reset: the global costmap has not shown the static map again within '
                                  '%.0f s of clear_costmaps: the next plan may cross walls', STATIC_MAP_WAIT_S)
                    return ', static map not seen again in the global costmap'
                self._static_map_seen.wait(min(left_s, 0.1))
        return ', static map back in the global costmap after %.2f s' % (time.time() - start)

    # ------------------------------------------------------------------ the clock loop's hooks
    def _handle_requests(self):
        pass   # callbacks act on the session at once, under the lock

    def _next_step_s(self):
        # type: () -> float
        """Up to the next rail tick."""
        tick_s = self._schedules['rails'].next_s
        now_s = self.session.time_s
        return tick_s - now_s if tick_s > now_s + 1e-9 else self.step_s

    def _publish_due(self, now_s, stamp, _events):
        if self._schedules['scan'].due(now_s):
            self._publish_scan(now_s)
        if self._schedules['odom'].due(now_s):
            self._publish_odom(stamp)
            if self.session.active:
                self.energy_pub.publish(Float64(self.session.true_energy_j))
        if self._schedules['cpufreq'].due(now_s):
            self._poll_cpufreq()
        self.battery.maybe_publish(now_s, stamp)

    def _scan_ranges_m(self, x_m, y_m, yaw_rad):
        return self.session.world.scan_ranges_m(x_m, y_m, yaw_rad, self._scan_angles, self.scan_range_max_m)

    def _publish_map(self):
        world = self.session.world
        grid = OccupancyGrid()
        grid.header.stamp = self.stamp(self.session.time_s)
        grid.header.frame_id = self.global_frame
        grid.info.map_load_time = grid.header.stamp
        grid.info.resolution = world.resolution_m
        grid.info.width = world.width_cells
        grid.info.height = world.height_cells
        grid.info.origin.position.x, grid.info.origin.position.y = world.origin_xy_m
        grid.info.origin.orientation = yaw_quaternion(0.0)
        grid.data = world.occupancy_values()
        self.map_pub.publish(grid)
