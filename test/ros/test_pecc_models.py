#!/usr/bin/env python3
"""rostest: pecc_node with ~models_dir, the models train_models saves, instead of a profile CSV.

- The node builds its table at start over the robot's frequencies (a Xavier-like cpufreq tree lists 29,
  the models were profiled on the 16 from 1113.6 MHz: those 16) x ~table_s_*_mps, never importing torch
  (an importable stand-in records any attempt), and decides with that table.
- A model file with a bad field stops the node at start, its message naming the file and the field.
"""
import json
import os
import sys
import tempfile
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus

import pecc_fixtures as fx
from pecc_ros1.decide import choose_ee
from pecc_ros1.models.table import profile_from_models

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.realpath(__file__))))
import hand_built_models as hb  # noqa: E402

RD_DES_M = 0.5
S_STEP_MPS = 0.1
TORCH_STANDIN = ('import os\n'
                 'open(os.environ["PECC_TORCH_MARKER"], "a").write("torch imported\\n")\n'
                 'raise ImportError("this robot has no torch")\n')


def block_torch(tmp_dir):
    """A torch package first on the children's PYTHONPATH that leaves a marker file when imported."""
    package = os.path.join(tmp_dir, 'no_torch', 'torch')
    os.makedirs(package)
    with open(os.path.join(package, '__init__.py'), 'w') as stream:
        stream.write(TORCH_STANDIN)
    marker = os.path.join(tmp_dir, 'torch_imported')
    os.environ['PECC_TORCH_MARKER'] = marker
    os.environ['PYTHONPATH'] = os.pathsep.join([os.path.dirname(package)] + [
        p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p])
    return marker


class TestPeccModels(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix='pecc_rostest_models_')
        self.models_dir = hb.write_models_dir(os.path.join(self.tmp, 'models'))
        self.cpu_root = fx.make_cpufreq_tree(self.tmp)
        self.torch_marker = block_torch(self.tmp)
        self.params = fx.node_params(self.tmp, profile='', models_dir=self.models_dir, cpufreq_root=self.cpu_root,
                                     table_s_step_mps=S_STEP_MPS, mode='ee', rd_des=RD_DES_M, pose_source='feedback')
        self.parts, self.processes = [], []
        self.observer = fx.Observer()

    def tearDown(self):
        fx.close_world(self.parts, self.processes, self.observer, self.tmp)

    def test_the_node_builds_its_table_from_the_models_and_decides_with_it(self):
        self.processes.append(fx.start_dwa_standin())
        node = fx.start_pecc_node(self.params)
        self.processes.insert(0, node)
        expected = profile_from_models(self.models_dir, hb.PROFILED_F_HZ, s_step_mps=S_STEP_MPS)
        self.assertEqual(expected.pair_count, 16 * 21)
        started = 'pecc_node: profile models in %s (%d pairs)' % (os.path.abspath(self.models_dir),
                                                                   expected.pair_count)
        fx.wait_for(lambda: started in node.output(), 10.0, started)
        self.assertIn('~models_dir: table built from %s: 16 frequencies 1.114..2.266 GHz x 21 speeds 0.4..2.4 m/s'
                      % self.models_dir, node.output())
        rails, pose, move_base = fx.RailPublisher(), fx.PosePublisher(), fx.FakeMoveBase()
        self.parts.extend([move_base, pose, rails])
        move_base.send_goal('m1')
        fx.wait_for(lambda: self.observer.status is not None and self.observer.status.task_id == 'm1'
                    and fx.finite(self.observer.status.s_max_mps), 15.0, 'a decision for m1')
        decision = choose_ee(expected, RD_DES_M)
        status = self.observer.status
        self.assertAlmostEqual(status.f_hz, decision.f_hz, delta=1.0)
        self.assertAlmostEqual(status.s_max_mps, decision.s_max_mps, places=6)
        self.assertLess(decision.f_hz, expected.f_max_hz)  # an inner pair: a mix-up of the grid would show
        move_base.finish('m1', GoalStatus.SUCCEEDED)
        self.assertFalse(os.path.exists(self.torch_marker), 'pecc_node imported torch')

    def test_a_bad_model_file_stops_the_node_naming_the_file_and_the_field(self):
        rd_path = os.path.join(self.models_dir, 'rd_model.json')
        with open(rd_path) as stream:
            document = json.load(stream)
        document['activation'] = 'sigmoid'
        with open(rd_path, 'w') as stream:
            json.dump(document, stream)
        node = fx.start_pecc_node(self.params, wait=False)
        self.processes.append(node)
        self.assertEqual(node.wait(30.0), 1, node.output())
        self.assertIn("pecc_node cannot start: ~models_dir: %s: field activation: 'sigmoid'" % rd_path, node.output())


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_models', TestPeccModels)
