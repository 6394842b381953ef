"""sim_demo: run launch/sim_demo.launch and end it cleanly when the demo client has printed its table.

    rosrun pecc_ros1 sim_demo [route:=PT] [seed:=9] [controllers:="ee pecc_cal"] ...
    rosrun pecc_ros1 sim_demo --help     # the launch file's arguments, their defaults and meaning

The arguments are the launch file's (NAME:=VALUE); anything else (a misspelt name, a missing ':=') is
refused with exit status 2 before anything starts, because roslaunch itself would silently ignore an
unknown argument and run the whole demo with the defaults. `roslaunch pecc_ros1 sim_demo.launch` does
the same, but ends through the client being a required node, which roslaunch announces as "REQUIRED
process has died" in red although nothing failed; this runner watches the client instead and shuts the
launch down with its exit status (1 when the launch ended without the client finishing).
"""
import os
import sys
import time
import xml.etree.ElementTree as ElementTree
from typing import List, Optional, Sequence, Tuple

USAGE = 'usage: rosrun pecc_ros1 sim_demo [-h] [NAME:=VALUE ...]'
# Set by this runner, not by the caller: it watches the client and ends the launch itself.
RUNNER_ARGUMENTS = {'demo_client_required': 'false'}

LaunchArgument = Tuple[str, Optional[str], str]   # name, default (None: required), doc


# ---------------------------------------------------------------------------------------- ROS-free
def launch_arguments(launch_path):
    # type: (str) -> List[LaunchArgument]
    """The arguments a caller may set on launch_path: its top-level <arg>s without a fixed value."""
    root = ElementTree.parse(launch_path).getroot()
    return [(element.get('name', ''), element.get('default'), ' '.join((element.get('doc') or '').split()))
            for element in root.findall('arg') if element.get('value') is None]


def check_arguments(arguments, declared):
    # type: (Sequence[str], Sequence[LaunchArgument]) -> None
    """ValueError naming the first argument that is not NAME:=VALUE with NAME one the caller may set."""
    names = [name for name, _default, _doc in declared if name not in RUNNER_ARGUMENTS]
    for argument in arguments:
        name, separator, _value = argument.partition(':=')
        if not separator or not name:
            raise ValueError('%r is not NAME:=VALUE (e.g. route:=PT)' % argument)
        if name in RUNNER_ARGUMENTS:
            raise ValueError('%s is set by sim_demo itself (%s: it ends the launch when the client is done); '
                             'use roslaunch pecc_ros1 sim_demo.launch to choose it' % (name, RUNNER_ARGUMENTS[name]))
        if name not in names:
            raise ValueError('unknown argument %r; sim_demo.launch takes: %s' % (name, ', '.join(names)))


def help_text(declared):
    # type: (Sequence[LaunchArgument]) -> str
    lines = [USAGE, '', __doc__.split('\n')[0], '', 'arguments (NAME:=VALUE):']
    for name, default, doc in declared:
        if name in RUNNER_ARGUMENTS:
            continue
        shown = '(required)' if default is None else 'default %s' % (default or "''")
        lines.append('  %-22s %s%s' % (name, shown, '; ' + doc if doc else ''))
    return '\n'.join(lines) + '\n'


# ---------------------------------------------------------------------------------------- the runner
def _launch_path():
    import rospkg
    return os.path.join(rospkg.RosPack().get_path('pecc_ros1'), 'launch', 'sim_demo.launch')


def _run_launch(launch_file, launch_args):
    # type: (str, List[str]) -> int
    import roslaunch

    class ClientWatcher(roslaunch.pmon.ProcessListener):
        """Remembers the demo client's exit status when its process ends."""

        def __init__(self):
            self.exit_code = None

        def process_died(self, process_name, exit_code):
            if process_name.startswith('demo_client'):
                self.exit_code = 0 if exit_code is None else exit_code

    run_id = roslaunch.rlutil.get_or_generate_uuid(None, False)
    roslaunch.configure_logging(run_id)
    watcher = ClientWatcher()
    runner_args = ['%s:=%s' % item for item in sorted(RUNNER_ARGUMENTS.items())]
    parent = roslaunch.parent.ROSLaunchParent(run_id, [(launch_file, launch_args + runner_args)],
                                              process_listeners=[watcher])
    parent.start()
    try:
        while watcher.exit_code is None and parent.runner is not None and parent.pm.is_alive():
            parent.spin_once()
            time.sleep(0.1)
    finally:
        parent.shutdown()
    return 1 if watcher.exit_code is None else watcher.exit_code


def main(argv=None):
    # type: (Optional[Sequence[str]]) -> int
    launch_args = list(sys.argv[1:] if argv is None else argv)
    launch_file = _launch_path()
    declared = launch_arguments(launch_file)
    if '-h' in launch_args or '--help' in launch_args:
        sys.stdout.write(help_text(declared))
        return 0
    try:
        check_arguments(launch_args, declared)
    except ValueError as error:
        sys.stderr.write('%s\nsim_demo: error: %s\n' % (USAGE, error))
        return 2
    return _run_launch(launch_file, launch_args)
