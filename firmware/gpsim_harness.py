"""Runs the robot firmware in gpsim: bytes onto RC7 at 2400 baud 8N1, registers and pins back.

Standard library only. A `Session` collects what should happen (bytes to send at given cycles,
samples of registers at given cycles, register writes to log, pins to record), writes one gpsim
command script, runs gpsim headless on it and parses what comes back:

    s = Session(cod_path, robot=1)
    end = s.send(bytes([0x55, 0x55, 0x55, 41, 8, 10]), at=ms(20))
    s.sample(end + ms(90))
    result = s.run()
    result.samples[0]['portd']

Timing is in instruction cycles: 4 MHz clock, 1 us per cycle (INTERFACES.md, Firmware).
The serial waveform is made here, bit by bit, as an asynchronous stimulus on the RX pin, so
every byte starts at a known cycle and a whole test can be batched into one gpsim run.

gpsim quirks handled here: it always exits 0 (the harness looks for `***ERROR`/`ERROR:` and for
its own end marker), it waits on stdin unless given /dev/null, its default clock for the
16F877 is not 4 MHz (`frequency` is set), and register names are lower case.
"""
from __future__ import annotations

import dataclasses
import os
import pathlib
import re
import shutil
import subprocess
import tempfile

FOSC_HZ = 4_000_000
CYCLES_PER_S = FOSC_HZ // 4           # one instruction cycle = 4 clocks
BAUD = 2400
BIT_CYCLES = CYCLES_PER_S / BAUD      # 416.67 cycles per bit
BYTE_CYCLES = 10 * BIT_CYCLES         # 8N1: start, 8 data, stop

END_MARKER = 'HARNESS_END_OF_SCRIPT'
# What a sample reads by default: the motor outputs, the robot number and the diagnostics.
DEFAULT_REGS = ('portd', 'ccpr1l', 'ccp1con', 'ccpr2l', 'ccp2con', 'portb', 'pr2',
                'my_robot', 'frames_ok', 'rx_errors')

HERE = pathlib.Path(__file__).resolve().parent
DEFAULT_COD = HERE / 'build' / 'robot.cod'


def ms(x: float) -> int:
    """Milliseconds to instruction cycles."""
    return round(x * CYCLES_PER_S / 1000)


def tools_missing() -> str | None:
    """Why the firmware cannot be built or simulated here, or None when it can."""
    for tool in ('gpasm', 'gpsim', 'make'):
        if shutil.which(tool) is None:
            return f'{tool} not installed (tools/setup installs gputils and gpsim as root)'
    return None


def build(firmware_dir: pathlib.Path = HERE) -> pathlib.Path:
    """make -C firmware; returns the .cod path. Raises RuntimeError with gpasm's output."""
    p = subprocess.run(['make', '-C', str(firmware_dir)], capture_output=True, text=True,
                       timeout=120)
    if p.returncode != 0:
        raise RuntimeError(f'firmware build failed:\n{p.stdout}\n{p.stderr}')
    return firmware_dir / 'build' / 'robot.cod'


@dataclasses.dataclass
class Write:
    cycle: int
    reg: str
    value: int


@dataclasses.dataclass
class Result:
    samples: list[dict[str, int]]
    sample_cycles: list[int]
    writes: list[Write]                      # logged register writes, in time order
    pins: dict[str, list[tuple[int, int]]]   # recorded pin: (cycle, level) at each change
    output: str

    def writes_to(self, reg: str) -> list[Write]:
        return [w for w in self.writes if w.reg == reg]


class Session:
    def __init__(self, cod: pathlib.Path = DEFAULT_COD, robot: int | None = None) -> None:
        """robot: what the DIP switch on RB0..RB1 says. A 0 bit is a closed switch (pin held
        low); a 1 bit is an open switch (the firmware's pull-up). None = all open (3)."""
        self.cod = pathlib.Path(cod)
        self.robot = 3 if robot is None else robot
        self._edges: list[tuple[int, int]] = []   # (cycle, level) on RC7, idle high
        self._line_free = 0                       # first cycle after the last byte sent
        self._samples: list[tuple[int, tuple[str, ...]]] = []
        self._logs: list[str] = []
        self._pins: list[str] = []

    # ---- what to do
    def send(self, data: bytes | list[int], at: int | None = None,
             bit_cycles: float = BIT_CYCLES) -> int:
        """Queues bytes back to back from cycle `at` (default: right after the last ones).
        Returns the cycle at which the last stop bit ends."""
        t = float(self._line_free if at is None else at)
        if t < self._line_free:
            raise ValueError('bytes overlap the ones already queued')
        level = self._edges[-1][1] if self._edges else 1
        for b in bytes(data):
            bits = [0] + [(b >> i) & 1 for i in range(8)] + [1]
            for k, bit in enumerate(bits):
                if bit != level:
                    self._edges.append((round(t + k * bit_cycles), bit))
                    level = bit
            t += 10 * bit_cycles
        self._line_free = int(round(t))
        return self._line_free

    def byte_starts(self, n: int, at: int, bit_cycles: float = BIT_CYCLES) -> list[int]:
        return [round(at + i * 10 * bit_cycles) for i in range(n)]

    def sample(self, cycle: int, regs: tuple[str, ...] = DEFAULT_REGS) -> int:
        """Reads registers at `cycle` (cycles must not decrease). Returns the sample index."""
        if self._samples and cycle < self._samples[-1][0]:
            raise ValueError('samples must be in time order')
        self._samples.append((int(cycle), tuple(regs)))
        return len(self._samples) - 1

    def log_writes(self, *regs: str) -> None:
        self._logs += regs

    def record_pin(self, pin: str) -> None:
        """Records every level change of a chip pin (e.g. 'portc2') with gpsim's FileRecorder."""
        self._pins.append(pin)

    # ---- the gpsim script
    def script(self, workdir: pathlib.Path) -> str:
        lines = [f'load s {self.cod}', f'frequency {FOSC_HZ}', 'module library libgpsim_modules']
        if self._edges:
            data = ',\n'.join(f'{c}, {v}' for c, v in self._edges)
            lines += ['stimulus asynchronous_stimulus', 'initial_state 1', 'start_cycle 0',
                      '{ ' + data + ' }', 'name rfdata', 'end',
                      'node rfline', 'attach rfline portc7 rfdata']
        else:   # an idle line: the receiver's output rests high
            lines += ['stimulus asynchronous_stimulus', 'initial_state 1', 'start_cycle 0',
                      '{ 1, 1 }', 'name rfdata', 'end', 'node rfline', 'attach rfline portc7 rfdata']
        closed = [f'portb{i}' for i in range(2) if not (self.robot >> i) & 1]
        if closed:
            lines += ['stimulus asynchronous_stimulus', 'initial_state 0', 'start_cycle 0',
                      '{ 1, 0 }', 'name dipground', 'end',
                      'node dipnode', 'attach dipnode ' + ' '.join(closed) + ' dipground']
        for k, pin in enumerate(self._pins):
            f = workdir / f'pin_{k}.txt'
            lines += [f'module load FileRecorder rec{k}', f'rec{k}.file = "{f}"',
                      f'node pinnode{k}', f'attach pinnode{k} {pin} rec{k}.pin']
        if self._logs:
            lines.append(f'log on {workdir / "writes.log"}')
            lines += [f'log w {r}' for r in self._logs]
        for cycle, regs in self._samples:
            lines += [f'break c {cycle}', 'run', *regs]
        lines += [f'symbol harness_end = "{END_MARKER}"', 'harness_end', 'quit', '']
        return '\n'.join(lines)

    def run(self, timeout: float = 240.0) -> Result:
        with tempfile.TemporaryDirectory(prefix='gpsim-') as tmp:
            work = pathlib.Path(tmp)
            (work / 'run.stc').write_text(self.script(work))
            env = dict(os.environ, DISPLAY='')
            p = subprocess.run(['gpsim', '-i', '-c', str(work / 'run.stc')],
                               stdin=subprocess.DEVNULL, capture_output=True, timeout=timeout,
                               env=env, cwd=tmp)
            out = p.stdout.decode(errors='replace') + p.stderr.decode(errors='replace')
            if '***ERROR' in out or 'ERROR:' in out:
                raise RuntimeError('gpsim reported an error:\n' + _error_context(out))
            if END_MARKER not in out:
                raise RuntimeError('gpsim stopped before the end of the script:\n' + out[-3000:])
            samples = _parse_samples(out, self._samples)
            writes = _parse_log(work / 'writes.log') if self._logs else []
            pins = {pin: _parse_recording(work / f'pin_{k}.txt') for k, pin in enumerate(self._pins)}
        return Result(samples, [c for c, _ in self._samples], writes, pins, out)


_VALUE = re.compile(r'(\w+) = 0x([0-9a-fA-F]+)\s*$')


def _error_context(out: str) -> str:
    lines = out.splitlines()
    i = next(k for k, l in enumerate(lines) if 'ERROR' in l)
    return '\n'.join(lines[max(0, i - 5):i + 5])


def _parse_samples(out: str, wanted: list[tuple[int, tuple[str, ...]]]) -> list[dict[str, int]]:
    """gpsim prints `name = 0xVALUE` for each register read, in script order."""
    queue = [(k, r) for k, (_, regs) in enumerate(wanted) for r in regs]
    samples: list[dict[str, int]] = [{} for _ in wanted]
    pos = 0
    for line in out.splitlines():
        m = _VALUE.search(line)
        if m and pos < len(queue) and m.group(1) == queue[pos][1]:
            samples[queue[pos][0]][m.group(1)] = int(m.group(2), 16)
            pos += 1
    if pos != len(queue):
        raise RuntimeError(f'read {pos} of {len(queue)} register values; unknown register '
                           f'{queue[pos][1]!r}?\n{out[-2000:]}')
    return samples


_LOG_CYCLE = re.compile(r'^0x([0-9A-Fa-f]{16}) ')
_LOG_WRITE = re.compile(r'Wrote: 0x([0-9A-Fa-f]+) to (\w+)\(0x[0-9A-Fa-f]+\)')


def _parse_log(path: pathlib.Path) -> list[Write]:
    """gpsim's log: a line starting with the 16-digit cycle, then `Wrote: ... to reg(addr)`."""
    writes, cycle = [], None
    if not path.exists():
        return writes
    for line in path.read_text(errors='replace').splitlines():
        m = _LOG_CYCLE.match(line)
        if m:
            cycle = int(m.group(1), 16)
            continue
        m = _LOG_WRITE.search(line)
        if m and cycle is not None and m.group(2) != 'status':
            writes.append(Write(cycle, m.group(2), int(m.group(1), 16)))
    return writes


def _parse_recording(path: pathlib.Path) -> list[tuple[int, int]]:
    """FileRecorder writes two lines per change: `cycle digital` then `cycle volts`."""
    if not path.exists():
        return []
    rows = [line.split() for line in path.read_text().splitlines() if line.strip()]
    changes = []
    for k in range(0, len(rows) - 1, 2):
        (c1, d), (c2, _v) = rows[k], rows[k + 1]
        if c1 != c2 or d not in ('0', '1'):
            raise RuntimeError(f'unexpected FileRecorder rows {rows[k]} {rows[k + 1]}')
        changes.append((int(c1), int(d)))
    return changes
