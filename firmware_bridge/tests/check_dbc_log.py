#!/usr/bin/env python3
"""Decodes a candump log with python-can and the bridge's DBC file, and checks it.

Independent of the C/C++ code on purpose: the DBC is parsed here (Debian 12
has no python3-cantools), the log is read by python-can's CanutilsLogReader,
and the CRC-8 SAE J1850 is computed from its definition. Checks:
  - every frame of a DBC message has the DBC's length;
  - CRC signal = CRC-8 SAE J1850 (0x1D, init 0xFF, xorout 0xFF) over the CAN
    ID (low, high byte) and data bytes 1..n-1;
  - Counter signal advances by exactly 1 (mod 256) per CAN ID;
  - enumerated signals (VAL_) only take listed values;
  - grids reassemble (header + data frames by SeqId/FrameIndex), optionally
    against synet-bridge-demo's pattern cell(r, c) = (7r + 3c + SourceFrame) % 16.
usage: check_dbc_log.py DBC LOG [--min-grids N] [--layout classic|fd] [--demo-pattern]
                                [--expect-stop-from K] [--allow-unknown]
"""
import argparse
import re
import sys

import can

BO_RE = re.compile(r'^BO_\s+(\d+)\s+(\w+)\s*:\s*(\d+)\s+(\w+)')
SG_RE = re.compile(r'^\s*SG_\s+(\w+)\s*(\S*)\s*:\s*(\d+)\|(\d+)@([01])([+-])\s*\(([^,]+),([^)]+)\)\s*\[([^|]*)\|([^\]]*)\]\s*"([^"]*)"')
VAL_RE = re.compile(r'^VAL_\s+(\d+)\s+(\w+)\s+(.*);')


class Signal:
    def __init__(self, name, start, length, intel, signed, factor, offset):
        self.name, self.start, self.length = name, start, length
        self.intel, self.signed, self.factor, self.offset = intel, signed, factor, offset

    def raw(self, data):
        if not self.intel:
            raise ValueError('Motorola byte order is not used by this protocol')
        value = int.from_bytes(bytes(data), 'little')
        v = (value >> self.start) & ((1 << self.length) - 1)
        if self.signed and v & (1 << (self.length - 1)):
            v -= 1 << self.length
        return v


def parse_dbc(path):
    messages, values = {}, {}
    current = None
    with open(path, encoding='latin-1') as f:
        for line in f:
            m = BO_RE.match(line)
            if m:
                current = {'id': int(m.group(1)), 'name': m.group(2), 'dlc': int(m.group(3)), 'signals': {}}
                messages[current['id']] = current
                continue
            m = SG_RE.match(line)
            if m and current is not None:
                if m.group(2):
                    raise ValueError('multiplexed signal %s: not expected in this DBC' % m.group(1))
                s = Signal(m.group(1), int(m.group(3)), int(m.group(4)), m.group(5) == '1', m.group(6) == '-',
                           float(m.group(7)), float(m.group(8)))
                if s.start + s.length > 8 * current['dlc']:
                    raise ValueError('%s.%s does not fit %d bytes' % (current['name'], s.name, current['dlc']))
                current['signals'][s.name] = s
                continue
            if not line.strip():
                current = None
            m = VAL_RE.match(line)
            if m:
                pairs = re.findall(r'(\d+)\s+"([^"]*)"', m.group(3))
                values[(int(m.group(1)), m.group(2))] = {int(k): v for k, v in pairs}
    return messages, values


def crc8_j1850(data):
    reg = 0xFF
    for b in data:
        reg ^= b
        for _ in range(8):
            reg = ((reg << 1) ^ 0x1D) & 0xFF if reg & 0x80 else (reg << 1) & 0xFF
    return reg ^ 0xFF


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('dbc')
    ap.add_argument('log')
    ap.add_argument('--min-grids', type=int, default=1)
    ap.add_argument('--layout', choices=['classic', 'fd'])
    ap.add_argument('--demo-pattern', action='store_true')
    ap.add_argument('--expect-stop-from', type=int, default=-1,
                    help='a STOP command with ReasonObstacle and SourceFrame K must be present')
    ap.add_argument('--allow-unknown', action='store_true')
    a = ap.parse_args()

    messages, values = parse_dbc(a.dbc)
    by_name = {m['name']: m for m in messages.values()}
    for need in ('SYNET_COMMAND', 'SYNET_HEARTBEAT', 'SYNET_GRID_HEADER', 'SYNET_GRID_DATA', 'SYNET_GRID_DATA_FD'):
        if need not in by_name:
            sys.exit('DBC lacks %s' % need)
    errors, counts, last_counter = [], {}, {}
    grids, current = [], {}
    first_stop_frame = None
    heartbeat_states = set()
    decoded_example = {}

    for msg in can.CanutilsLogReader(a.log):
        if msg.is_error_frame:
            continue
        m = messages.get(msg.arbitration_id) if not msg.is_extended_id else None
        if m is None:
            if not a.allow_unknown:
                errors.append('unknown frame %X' % msg.arbitration_id)
            continue
        name = m['name']
        counts[name] = counts.get(name, 0) + 1
        data = bytes(msg.data)
        if len(data) != m['dlc']:
            errors.append('%s with %d bytes, DBC says %d' % (name, len(data), m['dlc']))
            continue
        sig = {n: s.raw(data) for n, s in m['signals'].items()}
        phys = {n: s.raw(data) * s.factor + s.offset for n, s in m['signals'].items()}
        decoded_example.setdefault(name, phys)
        cid = msg.arbitration_id
        want = crc8_j1850(bytes([cid & 0xFF, cid >> 8]) + data[1:])
        if sig['CRC'] != want:
            errors.append('%s CRC %02X, expected %02X' % (name, sig['CRC'], want))
        if cid in last_counter and (last_counter[cid] + 1) % 256 != sig['Counter']:
            errors.append('%s counter %d after %d' % (name, sig['Counter'], last_counter[cid]))
        last_counter[cid] = sig['Counter']
        for (vid, vname), table in values.items():
            if vid == cid and vname in sig and vname not in ('ObstacleDistance', 'LatencyMs') \
                    and sig[vname] not in table:
                errors.append('%s.%s = %d is not in its VAL_ table' % (name, vname, sig[vname]))
        if name == 'SYNET_HEARTBEAT':
            heartbeat_states.add(values[(cid, 'State')].get(sig['State'], '?'))
        if name == 'SYNET_COMMAND' and sig['Command'] == 1 and sig['ReasonObstacle'] and first_stop_frame is None:
            first_stop_frame = sig['SourceFrame']
        if name == 'SYNET_GRID_HEADER':
            seq = sig['SeqId']
            g = current.setdefault(seq, {'data': {}})
            g.update(rows=sig['Rows'], cols=sig['Cols'], layout=sig['Layout'], source=sig['SourceFrame'],
                     cellbits=sig['CellBits'])
        elif name in ('SYNET_GRID_DATA', 'SYNET_GRID_DATA_FD'):
            per = 120 if name.endswith('_FD') else 8
            g = current.setdefault(sig['SeqId'], {'data': {}})
            g['data'][sig['FrameIndex']] = [sig['Cell%d' % k] for k in range(per)]
            g['per'] = per
        for seq in list(current):
            g = current[seq]
            if 'rows' in g and 'per' in g:
                n = g['rows'] * g['cols']
                if len(g['data']) == (n + g['per'] - 1) // g['per']:
                    cells = []
                    for i in range(len(g['data'])):
                        cells += g['data'][i]
                    g['cells'] = cells[:n]
                    grids.append(g)
                    del current[seq]

    for g in grids:
        if g['cellbits'] != 4:
            errors.append('grid with CellBits %d' % g['cellbits'])
        if a.layout and g['layout'] != (1 if a.layout == 'fd' else 0):
            errors.append('grid layout %d, expected %s' % (g['layout'], a.layout))
        if a.demo_pattern:
            for r in range(g['rows']):
                for c in range(g['cols']):
                    want = (7 * r + 3 * c + g['source']) % 16
                    got = g['cells'][r * g['cols'] + c]
                    if got != want:
                        errors.append('grid of frame %d cell (%d,%d) = %d, expected %d' % (g['source'], r, c, got, want))
                        break
    if len(grids) < a.min_grids:
        errors.append('%d complete grids, expected at least %d' % (len(grids), a.min_grids))
    if a.expect_stop_from >= 0 and first_stop_frame != a.expect_stop_from:
        errors.append('first obstacle STOP at source frame %s, expected %d' % (first_stop_frame, a.expect_stop_from))

    print('dbc check: %s' % ', '.join('%s=%d' % kv for kv in sorted(counts.items())))
    print('dbc check: %d grids, heartbeat states %s, first obstacle STOP at frame %s'
          % (len(grids), sorted(heartbeat_states), first_stop_frame))
    hb = decoded_example.get('SYNET_HEARTBEAT')
    if hb:
        print('dbc check: first heartbeat: ' + ' '.join('%s=%g' % (k, v) for k, v in hb.items()))
    if errors:
        for e in errors[:20]:
            print('DBC CHECK FAILED: ' + e)
        print('DBC CHECK FAILED: %d problems' % len(errors))
        return 1
    print('dbc check: OK')
    return 0


if __name__ == '__main__':
    sys.exit(main())
