#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""A seeded random campaign: N scenarios of random fault kinds, targets,
triggers, times and parameters (within the registry's ranges, read from
`hil faults --list`) on both robots, each run by `hil test` on a socket pair.
Every run must end with a verdict (exit 0 or 1: no crash, no sanitizer
report, no bad-input refusal of a scenario the registry allows) and account
for every frame: received = applied + rejected + dropped by a fault - added by
a fault + after the end + overflowed.

usage: random_campaign.py HIL SOURCE_ROOT [N] [SEED]"""
import json, os, random, re, subprocess, sys, tempfile

hil, root = sys.argv[1], sys.argv[2]
n = int(sys.argv[3]) if len(sys.argv) > 3 else 100
rng = random.Random(int(sys.argv[4]) if len(sys.argv) > 4 else 2026)

# the registry, as the program prints it
kinds, cur = {}, None
for line in subprocess.run([hil, 'faults', '--list'], capture_output=True, text=True, check=True).stdout.splitlines():
    m = re.match(r'  (\S+)\s+(\w+) seam, aimed by (\S+):', line)
    if m:
        cur = m.group(1)
        kinds[cur] = {'target': m.group(3), 'params': {}}
        continue
    m = re.match(r'      (\S+)\s+\[[^]]*\] default (\S+), range (\S+)\.\.(\S+):', line)
    if m and cur:
        kinds[cur]['params'][m.group(1)] = (float(m.group(3)), float(m.group(4)))
assert len(kinds) >= 20, kinds

robots = {
    'manta': {'config': 'configs/manta.yaml',
              'tx': ['Encoder_L1', 'Encoder_R2', 'Imu_Gyro', 'Depth', 'ServoFb_P1'],
              'rx': ['MotorCmd_L1', 'MotorCmd_R1', 'ServoCmd_T', 'CtrlHeartbeat'],
              'ports': ['depth', 'enc_counts.L1', 'enc_vel.R1', 'imu_w.z', 'att.pitch', 'servo_pos.T'],
              'motors': ['L1', 'L2', 'R1', 'R2'], 'servos': ['P1', 'P2', 'B1', 'B2', 'T'],
              'sides': ['L', 'R'], 'hinges': [],
              'only': {'plant.leak', 'plant.fin_damage'},
              'params': {'body_drag.scale': (0.3, 3), 'buoyancy.excess': (-0.05, 0.05),
                         'buoyancy.cb_x_m': (-0.03, 0.03), 'torque_sat.tau_max_Nm': (0.05, 5)}},
    'fish': {'config': 'configs/fish.yaml',
             'tx': ['Encoder_Wheel', 'Imu_Gyro', 'TailGyro1'],
             'rx': ['MotorCmd_Wheel', 'CtrlHeartbeat'],
             'ports': ['gyro.body', 'enc_counts.Wheel', 'enc_vel.Wheel', 'heading', 'hinge.tail1'],
             'motors': ['Wheel'], 'servos': [], 'sides': [], 'hinges': ['tail1', 'tail2'],
             'only': {'plant.hinge_stuck', 'plant.hinge_broken', 'plant.bearing_friction'},
             'params': {'passive_tail.free': (0, 1), 'added_mass.scale': (0, 2),
                        'rotor_speed_error.frac': (-0.07, 0.01)}},
}

def value(lo, hi):
    if rng.random() < 0.15:
        return rng.choice([lo, hi])
    if hi - lo > 1e4:   # a wide range: mostly its small values (a rate from its low end up)
        a, b = max(lo, -100), min(hi, 100)
        if b <= a:
            a, b = lo, min(hi, 10 * lo)
        return round(rng.uniform(a, b), 4)
    return round(rng.uniform(lo, hi), 6)

def fault(i, robot, dur, used):
    r = robots[robot]
    while True:
        k = rng.choice(sorted(kinds))
        t = kinds[k]['target']
        if k == 'bus.bitrate' and k in used:   # one bus, one bit rate
            continue
        used.add(k)
        if t == 'servo' and not r['servos']:
            continue
        other = [o for o in robots if o != robot][0]
        if k in robots[other]['only']:   # a fault of the other robot's plant
            continue
        break
    lines = [f'  - name: f{i}', f'    kind: {k}']
    if t == 'message':
        if k == 'sensor.dropout':
            lines.append(f'    message: {rng.choice(r["tx"])}')
        elif rng.random() < 0.15 and k != 'bus.freeze':
            lines += ['    message: all', f'    direction: {rng.choice(["rx", "tx"])}']
        else:
            d = rng.choice(['rx', 'tx'])
            lines.append(f'    message: {rng.choice(r[d])}')
    elif t == 'id':
        lines.append(f'    id: {hex(rng.choice([0x7F0, 0x123, 0x1ABCDE, 0x100, 0x020]))}')
    elif t == 'port':
        lines.append(f'    port: {rng.choice(r["ports"])}')
    elif t == 'motor':
        lines.append(f'    motor: {rng.choice(r["motors"])}')
    elif t == 'servo':
        lines.append(f'    servo: {rng.choice(r["servos"])}')
    elif t == 'side':
        lines.append(f'    side: {rng.choice(r["sides"])}')
    elif t == 'hinge':
        lines.append(f'    hinge: {rng.choice(r["hinges"])}')
    elif t == '(none)':
        pass
    elif t == 'param':
        pname = rng.choice(sorted(r['params']))
        lines.append(f'    param: {pname}')
    trig = rng.choice(['at_s', 'at_tick', 'when', 'after_frames', 'random_at_s', 'on_event'])
    if trig == 'at_s':
        lines.append(f'    at_s: {round(rng.uniform(0, dur), 3)}')
    elif trig == 'at_tick':
        lines.append(f'    at_tick: {rng.randrange(0, int(dur * 1000))}')
    elif trig == 'when':
        lines.append(f'    when: "t > {round(rng.uniform(0, dur), 2)} or abs(true.{rng.choice(r["ports"])}) > {rng.choice([0.1, 1, 100])}"')
    elif trig == 'after_frames':
        lines.append(f'    after_frames: {{message: {rng.choice(r["tx"] + r["rx"])}, count: {rng.randrange(1, 400)}}}')
    elif trig == 'on_event':
        kind = rng.choice(['stale', 'fresh', 'reject', 'overrun', 'lockstep_timeout', 'clamped'])
        what = rng.choice(['', ', what: ' + rng.choice(r['rx']), ', what: wrong_dlc'])
        lines.append(f'    on_event: {{kind: {kind}{what}, count: {rng.randrange(1, 3)}}}')
    else:
        a = round(rng.uniform(0, dur / 2), 3)
        lines.append(f'    random_at_s: [{a}, {round(rng.uniform(a, dur), 3)}]')
    if rng.random() < 0.7:
        d = round(rng.uniform(0.001, dur / 3), 3)
        lines.append(f'    duration_s: {d}')
        if trig in ('at_s', 'at_tick') and rng.random() < 0.3:
            lines += [f'    repeat: {rng.randrange(2, 4)}', f'    every_s: {round(d + rng.uniform(0.002, 0.3), 3)}']
        elif trig in ('when', 'on_event', 'after_frames') and rng.random() < 0.3:
            lines.append(f'    repeat: {rng.randrange(2, 4)}')
    ps = kinds[k]['params']
    if k == 'plant.param':   # a value in the parameter's own range
        lo, hi = r['params'][pname]
        lines.append(f'    params: {{value: {value(lo, hi):g}}}')
    elif k == 'plant.ramp':
        lo, hi = r['params'][pname]
        lines.append(f'    params: {{rate: {rng.uniform(-1, 1) * (hi - lo):g}}}')
    elif ps and rng.random() < 0.9:
        chosen = {p: value(*rng_) for p, rng_ in ps.items() if rng.random() < 0.7}
        if chosen:
            lines.append('    params: {' + ', '.join(f'{p}: {v:g}' for p, v in chosen.items()) + '}')
    return lines

tmp = tempfile.mkdtemp()
bad = []
totals = {'runs': 0, 'pass': 0, 'fail': 0, 'faults': 0, 'events': 0}
for run in range(n):
    robot = rng.choice(sorted(robots))
    dur = round(rng.uniform(0.5, 2.0), 2)
    lines = ['scenario:', f'  name: r{run}', f'  config: {os.path.join(root, robots[robot]["config"])}',
             f'  duration_s: {dur}', f'  seed: {rng.randrange(1 << 32)}', 'faults:']
    nf = rng.randrange(1, 6)
    used = set()
    for i in range(nf):
        lines += fault(i, robot, dur, used)
    if any(l.strip() == 'kind: bus.link_down' for l in lines):   # it stops a lockstep's clock
        lines.insert(4, '  mode: realtime')
    lines += ['expect:', '  - never: t > 1000', f'  - within_s: {round(rng.uniform(0, 0.5), 3)}',
              '    after: f0', f'    that: abs(true.{rng.choice(robots[robot]["ports"])}) >= 0']
    path = os.path.join(tmp, f'r{run}.yaml')
    open(path, 'w').write('\n'.join(lines) + '\n')
    try:
        p = subprocess.run([hil, 'test', path, '--out', os.path.join(tmp, f'out{run}'), '--quiet', '--json'],
                           capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        bad.append(f'r{run}: no verdict in 120 s\n' + '\n'.join(lines))
        continue
    totals['runs'] += 1
    if p.returncode not in (0, 1) or 'runtime error' in p.stderr or 'Sanitizer' in p.stderr:
        bad.append(f'r{run}: exit {p.returncode}: {p.stderr[-600:]}\n' + '\n'.join(lines))
        continue
    try:
        v = json.loads(p.stdout)
    except ValueError:
        bad.append(f'r{run}: no verdict JSON: {p.stdout[-300:]} {p.stderr[-300:]}')
        continue
    fr = v['frames']
    acc = fr['applied'] + fr['rejected'] + fr['rx_fault_dropped'] - fr['rx_fault_added'] + fr['after_end'] + fr['overflow']
    if fr['rx'] != acc:
        bad.append(f'r{run}: frames received {fr["rx"]} != accounted {acc}: {fr}')
    ev = sum(x['activations'] for x in v['faults'])
    totals['faults'] += nf
    totals['events'] += ev
    totals['pass' if v['verdict'] == 'pass' else 'fail'] += 1
    if v['fault_events_lost']:
        bad.append(f'r{run}: {v["fault_events_lost"]} fault events lost')
print(f'random campaign: {totals["runs"]} scenarios ({totals["faults"]} faults, {totals["events"]} activations; '
      f'{totals["pass"]} passed, {totals["fail"]} failed their expectations), {len(bad)} bad runs')
for b in bad[:10]:
    print('BAD', b)
sys.exit(1 if bad else 0)
