"""sim_demo rviz:=true: the launch argument exists, and the RViz node it starts opens rviz/pecc.rviz."""
import os
import xml.etree.ElementTree as ElementTree

import yaml

from pecc_ros1.ros.sim.sim_demo import check_arguments, launch_arguments

PACKAGE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LAUNCH = os.path.join(PACKAGE, 'launch', 'sim_demo.launch')


def test_rviz_is_an_argument_of_sim_demo_off_by_default():
    declared = dict((name, default) for name, default, _doc in launch_arguments(LAUNCH))
    assert declared['rviz'] == 'false'
    check_arguments(['rviz:=true'], launch_arguments(LAUNCH))


def test_the_rviz_node_opens_the_packages_config_which_shows_the_markers():
    nodes = [node for node in ElementTree.parse(LAUNCH).getroot().iter('node') if node.get('pkg') == 'rviz']
    assert [node.get('if') for node in nodes] == ['$(arg rviz)']
    assert nodes[0].get('args') == '-d $(find pecc_ros1)/rviz/pecc.rviz'
    with open(os.path.join(PACKAGE, 'rviz', 'pecc.rviz')) as stream:
        config = yaml.safe_load(stream)
    displays = dict((display['Name'], display) for display in config['Visualization Manager']['Displays'])
    markers = [d for d in displays.values() if d['Class'] == 'rviz/MarkerArray']
    assert [d['Marker Topic'] for d in markers] == ['/pecc/markers']
    assert config['Visualization Manager']['Global Options']['Fixed Frame'] == 'map'
    assert displays['Global plan']['Topic'] == '/move_base/NavfnROS/plan'
