#!/usr/bin/env python3
"""Measures the firmware's interrupt routine in gpsim: cycles from the vector to retfie.

    make -C firmware && python3 firmware/measure_isr.py

Sends a stream of packets (1..3 triples) for this robot and others, and garbage, stops at
every entry to `isr` and at its `retfie`, and prints the longest and typical times. At 4 MHz
a cycle is 1 us and a byte at 2400 baud is 4167 cycles, so the ratio says how much of the chip
a busy link uses. Standard library only (plus the shared codec when it is importable, for the
frames).
"""
from __future__ import annotations

import pathlib
import random
import re
import subprocess
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import gpsim_harness as gh  # noqa: E402


def retfie_address(lst: pathlib.Path) -> int:
    for line in lst.read_text().splitlines():
        m = re.match(r'^([0-9A-F]{4})\s+0009\s+\d+\s+retfie', line)
        if m:
            return int(m.group(1), 16)
    raise RuntimeError('retfie not found in the listing')


def main() -> int:
    cod = gh.build()
    rnd = random.Random(1)
    data = bytearray()
    for _ in range(40):
        # packets of 1..3 triples (a thesis frame is the one-triple packet)
        data += bytes([0x55, 0x55, 0x55])
        for robot in rnd.sample(range(3), rnd.randint(1, 3)):
            data += bytes([40 + robot, rnd.randrange(1, 10), rnd.randrange(11)])
        data += bytes(rnd.randrange(256) for _ in range(rnd.randrange(4)))
    s = gh.Session(cod, robot=0)
    end = s.send(bytes(data), at=gh.ms(20))
    with tempfile.TemporaryDirectory() as tmp:
        base = s.script(pathlib.Path(tmp)).split('symbol harness_end')[0]
        n_stops = 2 * (len(data) + 40 + end // 65536 + 10)
        script = base + f'break e isr\nbreak e 0x{retfie_address(cod.with_suffix(".lst")):x}\n'
        script += 'run\n' * n_stops + 'quit\n'
        path = pathlib.Path(tmp) / 'm.stc'
        path.write_text(script)
        out = subprocess.run(['gpsim', '-i', '-c', str(path)], stdin=subprocess.DEVNULL,
                             capture_output=True, text=True, timeout=300, cwd=tmp).stdout
    # gpsim prints the break's address, then the last instruction executed with its cycle.
    stops = [(int(c, 16), int(a, 16)) for a, c in
             re.findall(r'Execution at line_[0-9a-f]+\(0x([0-9a-f]+)\)\s+BREAK: #\d+\s+'
                        r'0x([0-9A-F]{16}) ', out)]
    lst = cod.with_suffix('.lst').read_text()
    isr = int(re.search(r'^isr\s+([0-9A-F]{8})', lst, re.MULTILINE).group(1), 16)
    times, entry = [], None
    for cycle, addr in stops:
        if addr == isr:
            entry = cycle
        elif entry is not None and cycle >= entry:
            times.append(cycle - entry)
            entry = None
    times = [t for t in times if t < end]
    if not times:
        print('no interrupts measured', file=sys.stderr)
        return 1
    times.sort()
    byte = gh.BYTE_CYCLES
    print(f'{len(times)} interrupts over {end / 1e6:.2f} s simulated ({len(data)} bytes)')
    print(f'{"figure":28s} {"cycles (us)":>12s} {"vs one byte (4167)":>20s}')
    for name, v in (('shortest', times[0]), ('median', times[len(times) // 2]),
                    ('longest', times[-1])):
        print(f'{name:28s} {v:12d} {v / byte:19.2%}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
