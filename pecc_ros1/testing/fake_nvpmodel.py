#!/usr/bin/env python3
"""A fake nvpmodel for tests: -q prints the mode as the real tool does, -m N applies mode N of the conf
(CPU_ONLINE, CPU MIN/MAX_FREQ) to a fake cpufreq tree, -f CONF reads another conf.

pecc_ros1.testing.fake_sysfs.make_fake_nvpmodel copies this file into a fake bin directory as
``nvpmodel``. It is its own small program (it imports nothing of pecc_ros1), so it cannot share a bug
with the parser it is used to test. Its state lives next to the copy: <copy>.json (conf and cpu_root),
.mode, .behaviour (ok, nvpm_error, fail, hang, garbage) and .log (one line of arguments per call).
"""
import json
import os
import re
import sys
import time

SCRIPT = os.path.abspath(__file__)



def settings():
    with open(SCRIPT + '.json') as handle:
        return json.load(handle)




def read(path, default=''):
    try:
        with open(path) as handle:
            return handle.read().strip()
    except IOError:
        return default


def write(path, value):
    with open(path, 'w') as handle:
        handle.write('%s\n' % value)


def parse(conf):
    params, modes, block, kind = {}, {}, None, None
    for line in read(conf).splitlines():
        line = line.strip()
        header = re.match(r'<\s*(\w+)\s+(.*?)\s*>$', line)
        if header:
            attrs = dict(re.findall(r'(\w+)=(\S+)', header.group(2)))
            kind = header.group(1)
            if kind == 'PARAM':
                block = params.setdefault(attrs['NAME'], {})
            elif kind == 'POWER_MODEL':
                block = modes.setdefault(int(attrs['ID']), {'name': attrs['NAME'], 'lines': []})
            else:
                block = None
            continue
        if not line or line.startswith('#') or block is None:
            continue
        words = line.split()
        if kind == 'PARAM' and len(words) == 2:
            block[words[0]] = words[1]
        elif kind == 'POWER_MODEL' and len(words) == 3:
            block['lines'].append(words)
    return params, modes


def fake_path(path, cpu_root):
    prefix = '/sys/devices/system/cpu'
    if cpu_root and path.startswith(prefix):
        return cpu_root + path[len(prefix):]
    return None


def apply(params, mode, cpu_root):
    online = set()
    for param, arg, value in mode['lines']:
        if param == 'CPU_ONLINE' and value == '1':
            online.add(int(arg.replace('CORE_', '')))
    for param, arg, value in mode['lines']:
        path = fake_path(params.get(param, {}).get(arg, ''), cpu_root)
        if path is None or not os.path.exists(path):
            continue
        if arg in ('MAX_FREQ', 'MIN_FREQ') and value == '-1':
            value = read(os.path.join(os.path.dirname(path), 'cpuinfo_max_freq' if arg == 'MAX_FREQ'
                                      else 'cpuinfo_min_freq'))
        write(path, value)
    policies = os.path.join(cpu_root or '', 'cpufreq')
    if not cpu_root or not os.path.isdir(policies):
        return
    for policy in os.listdir(policies):
        policy_dir = os.path.join(policies, policy)
        related = [int(c) for c in read(os.path.join(policy_dir, 'related_cpus')).split()]
        write(os.path.join(policy_dir, 'affected_cpus'), ' '.join(str(c) for c in related if c in online))


def main(argv):
    with open(SCRIPT + '.log', 'a') as log:
        log.write(' '.join(argv) + '\n')
    behaviour = read(SCRIPT + '.behaviour', 'ok')
    if behaviour == 'hang':
        time.sleep(60)
    if behaviour == 'fail':
        sys.stderr.write('nvpmodel: simulated failure\n')
        return 1
    config = settings()
    conf = argv[argv.index('-f') + 1] if '-f' in argv else config['conf']
    params, modes = parse(conf)
    current = int(read(SCRIPT + '.mode', '0'))
    if '-q' in argv:
        if behaviour == 'garbage':
            print('something unexpected')
            return 0
        print('NV Fan Mode:quiet')
        print('NV Power Mode: %s' % modes[current]['name'])
        print(current)
        return 0
    if '-m' in argv:
        wanted = int(argv[argv.index('-m') + 1])
        if behaviour == 'nvpm_error' or wanted not in modes:
            print('NVPM ERROR: Invalid mode id %d' % wanted)
            return 0   # the real tool may exit 0 after an NVPM ERROR
        apply(params, modes[wanted], config['cpu_root'])
        write(SCRIPT + '.mode', wanted)
        return 0
    print('usage: nvpmodel [-q] [-m MODE] [-f CONF]')
    return 1


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
