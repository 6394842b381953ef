#!/usr/bin/env python3
"""rostest: each fault pecc_node handles, injected.

Bad profile / bad parameters at start (refuses, non-zero exit, the validation message); no pose and no
or empty plan (holds); NaN, inf, negative, absurd and out-of-order samples (dropped and counted); a rail
going stale (estimated from the profile, flagged, resumed); a rail configured but never published
(stale, estimated, metered once it speaks); the pose missing from tf (feedback used) and lost mid-task
(pecc_delta holds its pair until it is back); the DWA server absent at start, gone mid-run
and back (retries, never crashes, diagnostics say so, the cap is re-applied); cpufreq writes refused
(logged once, speed-only, and what was changed is still restored); the cpufreq tree read-only, then
writable again (frequency control back within two control periods, the diagnostic OK and saying so).
"""
import errno
import math
import os
import shutil
import signal
import tempfile
import time
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from std_msgs.msg import Float64

import pecc_fixtures as fx

ERROR_LEVEL_ROSOUT = 8  # rosgraph_msgs/Log.ERROR


class TestStartup(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix='pecc_rostest_')

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def refused(self, params):
        process = fx.start_pecc_node(params, wait=False)
        code = process.wait(30.0)
        output = process.output()
        process.stop()
        self.assertIsNotNone(code, 'pecc_node should have exited:\n%s' % output)
        self.assertNotEqual(code, 0, output)
        self.assertIn('pecc_node cannot start', output)
        return output

    def test_bad_profile(self):
        path = os.path.join(self.tmp, 'bad_profile.csv')
        with open(path, 'w') as stream:
            stream.write('f_hz,s_max,power_w,rd_m\n1000000000,0.5,12,0.2\n1000000000,1.0,-3,0.4\n')
        output = self.refused(fx.node_params(self.tmp, profile=path))
        self.assertIn(path, output)
        self.assertIn('power_w', output)

    def test_khz_profile(self):
        # sysfs cpufreq speaks kHz: such a profile would pin every policy to ~1 MHz, so the node refuses it
        path = os.path.join(self.tmp, 'khz_profile.csv')
        with open(path, 'w') as stream:
            stream.write('f_hz,s_max,power_w,rd_m\n1113600,0.5,12,0.2\n2265600,0.5,14,0.1\n')
        output = self.refused(fx.node_params(self.tmp, profile=path))
        self.assertIn('%s:2: f_hz: ' % path, output)
        self.assertIn('it looks like kHz', output)

    def test_profile_rails_that_differ_from_the_metered_rails_are_warned(self):
        profile = fx.profile()
        profile.comments.append('rails: cpu, gpu, motors')  # as train_models writes it from the sweep log
        path = os.path.join(self.tmp, 'rails_profile.csv')
        profile.write_csv(path)
        process = fx.start_pecc_node(fx.node_params(self.tmp, profile=path))
        try:
            fx.wait_for(lambda: 'pecc_node: rails:' in process.output(), 20.0, 'the rails warning')
            output = process.output()
        finally:
            process.stop()
        self.assertIn("pecc_node: rails: the profile's power includes motors, which is not metered; battery is "
                      "metered but not in the profile's power (profile %s vs ~rails)" % path, output)

    def test_missing_profile_file(self):
        output = self.refused(fx.node_params(self.tmp, profile=os.path.join(self.tmp, 'nowhere.csv')))
        self.assertIn('nowhere.csv', output)

    def test_bad_rails(self):
        rails = [{'name': 'cpu', 'topic': '/power/cpu', 'type': 'Int32'}]
        output = self.refused(fx.node_params(self.tmp, rails=rails))
        self.assertIn('~rails[0]', output)
        self.assertIn('Int32', output)

    def test_unknown_mode_from_yaml(self):
        output = self.refused(fx.node_params(self.tmp, mode='fastest'))
        self.assertIn('fastest', output)


class TestSensorFaults(unittest.TestCase):
    """One node (pose from /move_base/feedback, frequency backend none); tests run in name order."""

    @classmethod
    def setUpClass(cls):
        cls.profile = fx.profile()
        cls.tmp, cls.observer, cls.standin, cls.node = fx.start_world(pose_source='feedback', stale_after_s=0.5)
        cls.rails = fx.RailPublisher()
        cls.pose = fx.PosePublisher(use_tf=False, enabled=False)  # test_1 starts without a pose
        cls.move_base = fx.FakeMoveBase()

    @classmethod
    def tearDownClass(cls):
        fx.close_world((cls.move_base, cls.pose, cls.rails), (cls.node, cls.standin), cls.observer, cls.tmp)

    def decisions_for(self, goal_id):
        return self.observer.rosout_lines(containing='task %s: Decision(' % goal_id)

    def wait_diagnostic(self, name, predicate, what):
        return fx.wait_for(lambda: self.observer.diagnostic(name) and predicate(*self.observer.diagnostic(name))
                           and self.observer.diagnostic(name), 5.0, what)

    def test_1_no_pose_and_no_plan_hold_then_empty_plan_is_ignored(self):
        self.move_base.send_goal('p1', plan=False)
        fx.wait_for(lambda: self.observer.status and self.observer.status.task_id == 'p1', 5.0, 'task p1')
        self.wait_diagnostic('Plan and pose',
                             lambda level, message, values: level == 1 and 'no plan and no pose' in message,
                             'a warning: no plan and no pose')
        self.move_base.publish_plan(fx.straight_plan(10.0))
        self.wait_diagnostic('Plan and pose',
                             lambda level, message, values: level == 1 and message.startswith('no pose'),
                             'a warning: no pose')
        time.sleep(1.0)
        self.assertEqual(self.decisions_for('p1'), [], 'no decision without a pose')
        self.pose.enabled = True
        fx.wait_for(lambda: self.decisions_for('p1'), 5.0, 'the decision once the pose arrives')
        fx.wait_for(lambda: fx.close(self.observer.status.remaining_distance_m, 10.0), 5.0, 'd_r = 10 m')
        empty = fx.straight_plan(10.0)
        empty.poses = []
        self.move_base.publish_plan(empty)
        fx.wait_for(lambda: self.observer.rosout_lines(containing='empty plan ignored'), 5.0, 'the empty plan warning')
        time.sleep(0.5)
        self.assertAlmostEqual(self.observer.status.remaining_distance_m, 10.0, places=6)
        self.assertEqual(len(self.decisions_for('p1')), 1, 'an empty plan changes nothing')
        self.move_base.finish('p1', GoalStatus.SUCCEEDED)
        fx.wait_for(lambda: len(fx.ledger(self.tmp)) == 1, 5.0, 'the p1 ledger line')

    def test_2_bad_samples_are_dropped_and_counted(self):
        self.move_base.send_goal('p2')
        fx.wait_for(lambda: self.decisions_for('p2'), 5.0, 'the p2 decision')
        time.sleep(0.5)
        self.rails.inject('cpu', [float('nan'), float('inf'), -5.0, 5000.0])  # 5000 W > ~max_power_w 2000
        self.rails.inject('gpu', [float('-inf')])
        # The battery rail is stamped by its header: a stamp older than the last one is out of order.
        self.rails.inject_battery_stamp('battery', rospy.Time.now() - rospy.Duration(0.5))
        self.wait_diagnostic('Power rails', lambda level, message, values: values.get('cpu dropped invalid') == '4'
                             and values.get('gpu dropped invalid') == '1'
                             and values.get('battery dropped out of order') == '1', 'the drop counters')
        time.sleep(1.0)
        self.move_base.finish('p2', GoalStatus.SUCCEEDED)
        record = fx.wait_for(lambda: len(fx.ledger(self.tmp)) == 2 and fx.ledger(self.tmp)[-1], 5.0, 'p2 ledger')
        self.assertEqual(record['rails']['cpu']['dropped_invalid'], 4)
        self.assertEqual(record['rails']['gpu']['dropped_invalid'], 1)
        self.assertEqual(record['rails']['battery']['dropped_out_of_order'], 1)
        # Had any of them been integrated the energy would be NaN, or thousands of joules.
        self.assertAlmostEqual(record['energy_j'], fx.TOTAL_POWER_W * record['duration_s'],
                               delta=fx.TOTAL_POWER_W * 0.15)

    def test_3_stale_rail_is_estimated_flagged_and_resumes(self):
        self.move_base.send_goal('p3')
        fx.wait_for(lambda: self.decisions_for('p3'), 5.0, 'the p3 decision')
        time.sleep(0.5)
        predicted_w = self.profile.lookup(self.observer.status.f_hz, self.observer.status.s_max_mps)[0]
        self.rails.pause('gpu')
        fx.wait_for(lambda: self.observer.status.sensor_stale, 3.0, 'sensor_stale')
        self.wait_diagnostic('Power rails', lambda level, message, values: level == 1 and 'gpu' in message,
                             'a stale warning naming gpu')
        first = self.observer.status
        # Rails are stamped on arrival: 4 s keeps a receive thread's lag well inside the 1.5 W allowed.
        time.sleep(4.0)
        last = self.observer.status
        self.assertTrue(last.sensor_stale)
        rate_w = (last.energy_consumed_j - first.energy_consumed_j) / (last.header.stamp - first.header.stamp).to_sec()
        # The stale rail is charged its share (5 of 21 W measured so far) of the chosen pair's predicted power.
        expected_w = fx.RAIL_POWER_W['cpu'] + fx.RAIL_POWER_W['battery'] + predicted_w * 5.0 / fx.TOTAL_POWER_W
        self.assertAlmostEqual(rate_w, expected_w, delta=1.5)
        self.rails.resume('gpu')
        fx.wait_for(lambda: not self.observer.status.sensor_stale, 3.0, 'sensor_stale cleared')
        self.wait_diagnostic('Power rails', lambda level, message, values: level == 0
                             and values.get('gpu stale periods') == '1', 'rails fresh again, one stale period')
        self.move_base.finish('p3', GoalStatus.SUCCEEDED)
        record = fx.wait_for(lambda: len(fx.ledger(self.tmp)) == 3 and fx.ledger(self.tmp)[-1], 5.0, 'p3 ledger')
        self.assertGreater(record['estimated_energy_j'], 0.9 * 2.0 * predicted_w * 5.0 / fx.TOTAL_POWER_W)
        self.assertEqual(record['rails']['gpu']['stale_periods'], 1)


class TestSilentRail(unittest.TestCase):
    """A rail configured but never published: stale after stale_after_s + ~rail_first_sample_grace_s (5 s)
    since metering started, flagged, its power estimated (the chosen pair's prediction minus the live
    rails), metered once it speaks."""

    SILENT = {'name': 'motors', 'topic': '/power/motors', 'type': 'Float64'}

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix='pecc_rostest_')
        self.profile = fx.profile()
        self.observer = fx.Observer()
        self.processes = [fx.start_pecc_node(fx.node_params(
            self.tmp, rails=fx.RAILS + [self.SILENT], pose_source='feedback', stale_after_s=0.5, mode='fixed',
            fixed_f_hz=0.0, fixed_s_max_mps=1.2))]  # f: the profile's highest
        self.processes.append(fx.start_dwa_standin())
        self.parts = [fx.RailPublisher(), fx.PosePublisher(), fx.FakeMoveBase()]

    def tearDown(self):
        fx.close_world(self.parts, self.processes, self.observer, self.tmp)

    def test_a_rail_never_published_is_stale_estimated_and_metered_once_it_speaks(self):
        move_base = self.parts[2]
        # Until the test's publishers connect, every rail is silent; then only motors is.
        only_motors = 'stale, power estimated from the profile: motors (nothing received since start)'
        fx.wait_for(lambda: self.observer.diagnostic('Power rails')
                    and self.observer.diagnostic('Power rails')[:2] == (1, only_motors), 5.0,
                    'a stale warning naming motors alone')
        fx.wait_for(lambda: self.observer.status.sensor_stale, 3.0, '~status to say sensor_stale')
        move_base.send_goal('s1')
        fx.wait_for(lambda: self.observer.rosout_lines(containing='task s1: Decision('), 5.0, 'the s1 decision')
        fx.wait_for(lambda: fx.finite(self.observer.status.s_max_mps), 5.0, 'the pair in ~status')
        time.sleep(0.5)
        predicted_w = self.profile.lookup(self.observer.status.f_hz, self.observer.status.s_max_mps)[0]
        self.assertGreater(predicted_w, fx.TOTAL_POWER_W + 5.0, 'the test needs a prediction above the live rails')
        first = self.observer.status
        # Rails are stamped on arrival: 4 s keeps a receive thread's lag well inside the 1.5 W allowed.
        time.sleep(4.0)
        last = self.observer.status
        self.assertTrue(last.sensor_stale)
        rate_w = (last.energy_consumed_j - first.energy_consumed_j) / (last.header.stamp - first.header.stamp).to_sec()
        # The live rails' 21 W plus the silent rail's estimate (prediction - 21 W): the prediction.
        self.assertAlmostEqual(rate_w, predicted_w, delta=1.5)
        self.assertAlmostEqual(last.power_w, predicted_w, delta=0.5)
        move_base.finish('s1', GoalStatus.SUCCEEDED)
        record = fx.wait_for(lambda: fx.ledger(self.tmp) and fx.ledger(self.tmp)[-1], 5.0, 's1 ledger')
        self.assertAlmostEqual(record['estimated_energy_j'], (predicted_w - fx.TOTAL_POWER_W) * record['duration_s'],
                               delta=0.15 * (predicted_w - fx.TOTAL_POWER_W) * record['duration_s'])
        self.assertEqual(record['rails']['motors']['samples'], 0)
        self.assertEqual(record['rails']['motors']['stale_periods'], 1)
        # It speaks at last: metering resumes, the flag and the warning go.
        motors = rospy.Publisher('/power/motors', Float64, queue_size=10)
        fx.wait_for(lambda: motors.get_num_connections() > 0, 10.0, 'pecc_node to subscribe to /power/motors')
        self.parts.append(fx.Repeater(0.05, lambda: motors.publish(Float64(3.0))))
        fx.wait_for(lambda: not self.observer.status.sensor_stale, 3.0, 'sensor_stale cleared')
        fx.wait_for(lambda: self.observer.diagnostic('Power rails')[0] == 0
                    and self.observer.diagnostic('Power rails')[2].get('motors power [W]') == '3.000',
                    5.0, 'every rail fresh, motors at 3 W')


class TestPoseTimeout(unittest.TestCase):
    """pose_source auto with no tf published (the transform is missing: the pose comes from move_base's
    feedback), and a pose that stops mid-task under pecc_delta: no decision while it is older than
    ~pose_timeout_s, a warning naming it, decisions again once it is back."""

    POSE_TIMEOUT_S = 1.5

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix='pecc_rostest_')
        self.observer = fx.Observer()
        self.processes = [fx.start_dwa_standin()]
        self.processes.insert(0, fx.start_pecc_node(fx.node_params(
            self.tmp, pose_source='auto', pose_timeout_s=self.POSE_TIMEOUT_S, mode='pecc_delta', delta=0.5)))
        self.pose = fx.PosePublisher(use_tf=False)
        self.move_base = fx.FakeMoveBase()
        self.parts = [fx.RailPublisher(), self.pose, self.move_base]
        self.budget_pub = rospy.Publisher(fx.NODE + '/budget', Float64, queue_size=1)
        fx.wait_for(lambda: self.budget_pub.get_num_connections() > 0, 10.0, 'the ~budget subscriber')

    def tearDown(self):
        fx.close_world(self.parts, self.processes, self.observer, self.tmp)

    def decisions(self):
        return self.observer.rosout_lines(containing='task t1: Decision(')

    def inputs(self):
        return self.observer.diagnostic('Plan and pose') or (None, '', {})

    def publish_budget(self, budget_j, target):
        taken = 'budget %.1f J for %s' % (budget_j, target)
        self.budget_pub.publish(Float64(budget_j))
        fx.wait_for(lambda: self.observer.rosout_lines(containing=taken), 5.0, taken)

    def test_a_pose_lost_mid_task_holds_the_pair_until_it_is_back(self):
        self.publish_budget(100.0, 'the next task')  # 10 J/m on 10 m: the least-J/m pair, whatever is used
        self.move_base.send_goal('t1')
        fx.wait_for(self.decisions, 5.0, 'the t1 decision')
        # No tf is published: the pose comes from the feedback, with tf paused meanwhile (said so).
        values = fx.wait_for(lambda: self.inputs()[0] == 0 and self.inputs()[2].get('pose source') == 'feedback'
                             and self.inputs()[2].get('tf', '').startswith('paused') and self.inputs()[2], 5.0,
                             'Plan and pose OK, the pose from the feedback, tf paused')
        self.assertEqual(values['tf'], "paused while move_base's feedback is fresh")
        first = self.observer.status
        self.pose.enabled = False
        level, message, values = fx.wait_for(lambda: self.inputs()[0] == 1 and self.inputs(), 5.0,
                                             'the pose-lost warning')
        self.assertIn('pose lost', message)
        self.assertIn('~pose_timeout_s %.1f' % self.POSE_TIMEOUT_S, message)
        self.assertGreater(float(values['pose age [s]']), self.POSE_TIMEOUT_S)
        fx.wait_for(lambda: self.observer.rosout_lines(containing='pose lost'), 3.0, "'pose lost' on /rosout")
        fx.wait_for(lambda: math.isnan(self.observer.status.remaining_distance_m), 3.0, 'd_r unknown')
        held = len(self.decisions())
        # A budget that asks for a much faster pair: with the last pose still taken for the robot's, it
        # would be decided at once.
        self.publish_budget(5000.0, 'task t1')
        time.sleep(6 * 0.5)  # six decision periods
        self.assertEqual(len(self.decisions()), held, 'no decision without a fresh pose')
        self.assertEqual(self.observer.status.s_max_mps, first.s_max_mps, 'the pair is held')
        self.pose.enabled = True
        fx.wait_for(lambda: len(self.decisions()) > held, 5.0, 'a decision once the pose is back')
        fx.wait_for(lambda: self.inputs()[0] == 0, 5.0, 'Plan and pose OK again')
        self.assertTrue(self.observer.rosout_lines(containing='pose back'))
        status = fx.wait_for(lambda: self.observer.status.s_max_mps > first.s_max_mps and self.observer.status,
                             5.0, 'the faster pair of the new budget')
        self.assertAlmostEqual(status.remaining_distance_m, 10.0, places=6)
        self.move_base.finish('t1', GoalStatus.SUCCEEDED)
        fx.wait_for(lambda: len(fx.ledger(self.tmp)) == 1, 5.0, 'the t1 ledger line')


def sysfs_write_refused(path):
    """True when opening path for writing fails with EACCES even for root (a read-only sysfs attribute)."""
    try:
        fd = os.open(path, os.O_WRONLY)
    except OSError as error:
        return error.errno == errno.EACCES
    os.close(fd)  # nothing written
    return False


class TestActuatorFaults(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix='pecc_rostest_')
        self.cpu_root = fx.make_cpufreq_tree(self.tmp)
        self.observer = fx.Observer()
        self.parts = []
        self.processes = []

    def tearDown(self):
        fx.close_world(self.parts, self.processes, self.observer, self.tmp)

    def start_world(self, **params):
        node = fx.start_pecc_node(fx.node_params(self.tmp, frequency_backend='cpufreq', cpufreq_root=self.cpu_root,
                                                 pose_source='feedback', **params))
        self.processes.append(node)
        self.parts += [fx.RailPublisher(), fx.PosePublisher()]
        move_base = fx.FakeMoveBase()
        self.parts.append(move_base)
        return node, move_base

    def speed_diagnostic(self, level, text):
        return fx.wait_for(lambda: self.observer.diagnostic('Speed actuator (DWA)')
                           and self.observer.diagnostic('Speed actuator (DWA)')[0] == level
                           and text in self.observer.diagnostic('Speed actuator (DWA)')[1], 8.0,
                           'DWA diagnostics level %d with %r (last: %r)'
                           % (level, text, self.observer.diagnostic('Speed actuator (DWA)')))

    def test_dwa_absent_at_start_gone_mid_run_and_back(self):
        if rospy.has_param(fx.DWA_NS):
            rospy.delete_param(fx.DWA_NS)
        node, move_base = self.start_world()
        self.speed_diagnostic(2, 'unreachable')
        move_base.send_goal('d1')
        fx.wait_for(lambda: self.observer.rosout_lines(containing='task d1: Decision('), 5.0, 'the d1 decision')
        fx.wait_for(lambda: self.observer.status.actuator_error, 3.0, 'actuator_error while DWA is absent')
        status = self.observer.status
        # The frequency is applied whatever DWA does.
        fx.wait_for(lambda: fx.policy_files(self.cpu_root, 'scaling_setspeed') == [fx.khz(status.f_hz)] * 4, 5.0,
                    'the frequency without DWA')
        standin = fx.start_dwa_standin()
        self.processes.append(standin)
        fx.wait_for(lambda: fx.dwa_values(self.observer)[:2] == (status.s_max_mps, status.s_max_mps), 8.0,
                    'the cap once DWA appears')
        fx.wait_for(lambda: not self.observer.status.actuator_error, 3.0, 'actuator_error cleared')
        self.speed_diagnostic(0, 'cap %.3f' % status.s_max_mps)
        standin.stop()
        self.speed_diagnostic(2, 'unreachable')
        self.assertIsNone(node.popen.poll(), 'pecc_node must survive DWA going away')
        # A restarted move_base starts from its YAML (here: DWA's defaults), not from PECC's cap.
        rospy.delete_param(fx.DWA_NS)
        self.processes.append(fx.start_dwa_standin())
        fx.wait_for(lambda: fx.dwa_values(self.observer)[:2] == (status.s_max_mps, status.s_max_mps), 8.0,
                    'the cap re-applied to the restarted DWA')
        self.speed_diagnostic(0, 'cap')
        move_base.finish('d1', GoalStatus.SUCCEEDED)
        fx.wait_for(lambda: len(fx.ledger(self.tmp)) == 1, 5.0, 'the d1 ledger line')

    def test_cpufreq_permission_denied_is_logged_once_then_speed_only(self):
        refusing = '/sys/devices/system/cpu/online'
        self.assertTrue(sysfs_write_refused(refusing), '%s must refuse writes to inject EACCES' % refusing)
        setspeed = os.path.join(self.cpu_root, 'cpufreq', 'policy4', 'scaling_setspeed')
        os.remove(setspeed)
        os.symlink(refusing, setspeed)
        self.processes.append(fx.start_dwa_standin())
        node, move_base = self.start_world(mode='pecc_delta', delta=0.5)
        budget_pub = rospy.Publisher(fx.NODE + '/budget', Float64, queue_size=1, latch=True)
        budget_pub.publish(Float64(320.0))
        fx.wait_for(lambda: self.observer.rosout_lines(containing='budget 320.0 J'), 5.0, 'the budget')
        move_base.send_goal('c1')
        # Standing still, the budget drains and pecc_delta changes pairs: several frequency requests.
        fx.wait_for(lambda: len(self.observer.rosout_lines(containing='task c1: Decision(')) >= 3, 15.0,
                    'three decisions')
        fx.wait_for(lambda: self.observer.status.actuator_error, 3.0, 'actuator_error')
        fx.wait_for(lambda: fx.dwa_values(self.observer)[:2] == (self.observer.status.s_max_mps,) * 2, 5.0,
                    'the speed cap still follows the decisions')
        diagnostic = fx.wait_for(lambda: self.observer.diagnostic('Frequency actuator'), 5.0, 'frequency diagnostics')
        self.assertEqual(diagnostic[0], 2, diagnostic)
        self.assertIn('Permission denied', diagnostic[1])
        self.assertIn('speed-only', diagnostic[1])
        errors = self.observer.rosout_lines(level=ERROR_LEVEL_ROSOUT, containing='frequency control is off')
        self.assertEqual(len(errors), 1, errors)
        self.assertIn('scaling_setspeed', errors[0])
        # The governor was switched before the refused write: shutdown still puts back what it found.
        self.assertIn('userspace', fx.policy_files(self.cpu_root, 'scaling_governor'))
        node.signal(signal.SIGINT)
        self.assertEqual(node.wait(15.0), 0, node.output())
        self.assertEqual(fx.policy_files(self.cpu_root, 'scaling_governor'), ['schedutil'] * 4)
        self.assertEqual(fx.ledger(self.tmp)[-1]['outcome'], 'shutdown')

    def test_cpufreq_read_only_then_writable_gives_frequency_control_back(self):
        control_rate_hz = 2.0  # two periods (1 s) well above the graph's own delays on a loaded machine
        self.processes.append(fx.start_dwa_standin())
        node, move_base = self.start_world(mode='fixed', fixed_f_hz=0.0, fixed_s_max_mps=1.0,
                                           control_rate_hz=control_rate_hz)
        found = fx.policy_files(self.cpu_root, 'scaling_setspeed')
        read_only = fx.ReadOnly(self.cpu_root)
        read_only.set()  # the tree remounted read-only, as a sysfs briefly busy or a udev rule not there yet
        move_base.send_goal('c2')
        fx.wait_for(lambda: self.observer.rosout_lines(containing='task c2: Decision('), 5.0, 'the c2 decision')
        fx.wait_for(lambda: self.observer.status.actuator_error, 3.0, 'actuator_error')
        level, message, values = fx.wait_for(
            lambda: self.observer.diagnostic('Frequency actuator')
            and self.observer.diagnostic('Frequency actuator')[0] == 2
            and self.observer.diagnostic('Frequency actuator'), 5.0, 'the Frequency actuator ERROR')
        self.assertIn('Read-only file system', message)
        self.assertIn('speed-only', message)
        self.assertEqual(fx.policy_files(self.cpu_root, 'scaling_setspeed'), found)
        f_hz = self.observer.status.f_hz
        read_only.clear()
        fx.wait_for(lambda: fx.policy_files(self.cpu_root, 'scaling_setspeed') == [fx.khz(f_hz)] * 4,
                    2.0 / control_rate_hz, 'frequency control back within two control periods')
        fx.wait_for(lambda: not self.observer.status.actuator_error, 2.0 / control_rate_hz, 'actuator_error cleared')
        level, message, values = fx.wait_for(
            lambda: self.observer.diagnostic('Frequency actuator')
            and self.observer.diagnostic('Frequency actuator')[0] == 0
            and self.observer.diagnostic('Frequency actuator'), 5.0, 'the Frequency actuator OK again')
        self.assertIn('%.4g GHz applied' % (f_hz / 1e9), message)
        self.assertIn('recovered after', message)
        self.assertIn('Read-only file system', message)
        self.assertEqual(values['faults'], '1')
        errors = self.observer.rosout_lines(level=ERROR_LEVEL_ROSOUT, containing='frequency control is off')
        self.assertEqual(len(errors), 1, errors)
        self.assertEqual(len(self.observer.rosout_lines(containing='frequency control resumed')), 1)
        node.signal(signal.SIGINT)
        self.assertEqual(node.wait(15.0), 0, node.output())
        self.assertEqual(fx.policy_files(self.cpu_root, 'scaling_governor'), ['schedutil'] * 4)


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_faults', '__main__')
