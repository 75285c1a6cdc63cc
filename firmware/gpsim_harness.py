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
    def __init__(self, cod: pathlib.Path = DEFAULT_COD, robot: int | None = None,
                 drive_rx: bool = True) -> None:
        """robot: the DIP switch on RB0..RB1, both pins driven to its bits (RB0 = bit 0).
        None drives both high: 3, the setting that accepts no frame.
        drive_rx=False leaves RC7 to the test's own setup() (e.g. gpsim's usart module)."""
        self.drive_rx = drive_rx
        self.cod = pathlib.Path(cod)
        self.robot = 3 if robot is None else robot
        self._switch_later: tuple[int, int] | None = None
        self._setup: list[str] = []
        self._commands: dict[int, list[str]] = {}   # sample index -> commands run before it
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

    def send_edges(self, edges: list[tuple[int, int]], idle_after: int = 0) -> int:
        """Queues raw (cycle, level) changes on the line (noise, not bytes); they must come
        after what is queued. The line is then left high (idle) for idle_after cycles.
        Returns the first cycle after that."""
        level = self._edges[-1][1] if self._edges else 1
        for c, v in edges:
            if c < self._line_free:
                raise ValueError('edges overlap what is already queued')
            if v != level:
                self._edges.append((int(c), v))
                level = v
            self._line_free = int(c)
        if level == 0:
            self._line_free += 1
            self._edges.append((self._line_free, 1))
        self._line_free += idle_after
        return self._line_free

    def sample(self, cycle: int, regs: tuple[str, ...] = DEFAULT_REGS) -> int:
        """Reads registers at `cycle` (cycles must not decrease). Returns the sample index."""
        if self._samples and cycle < self._samples[-1][0]:
            raise ValueError('samples must be in time order')
        self._samples.append((int(cycle), tuple(regs)))
        return len(self._samples) - 1

    def setup(self, *commands: str) -> None:
        """Extra gpsim commands after loading (e.g. modules and nodes of a test's own)."""
        self._setup += commands

    def command_at(self, cycle: int, *commands: str) -> None:
        """Runs gpsim commands when the simulation reaches `cycle` (in time order with samples)."""
        k = self.sample(cycle, ())
        self._commands[k] = list(commands)

    def set_switch(self, cycle: int, robot: int) -> None:
        """Moves the DIP switch to `robot` at `cycle` (the firmware reads it only at reset)."""
        self._switch_later = (int(cycle), robot)

    def log_writes(self, *regs: str) -> None:
        self._logs += regs

    def record_pin(self, pin: str) -> None:
        """Records every level change of a chip pin (e.g. 'portc2') with gpsim's FileRecorder."""
        self._pins.append(pin)

    # ---- the gpsim script
    def script(self, workdir: pathlib.Path) -> str:
        lines = [f'load s {self.cod}', f'frequency {FOSC_HZ}', 'module library libgpsim_modules']
        if not self.drive_rx:
            if self._edges:
                raise ValueError('bytes queued but drive_rx is False')
        elif self._edges:
            data = ',\n'.join(f'{c}, {v}' for c, v in self._edges)
            lines += ['stimulus asynchronous_stimulus', 'initial_state 1', 'start_cycle 0',
                      '{ ' + data + ' }', 'name rfdata', 'end',
                      'node rfline', 'attach rfline portc7 rfdata']
        else:   # an idle line: the receiver's output rests high
            lines += ['stimulus asynchronous_stimulus', 'initial_state 1', 'start_cycle 0',
                      '{ 1, 1 }', 'name rfdata', 'end', 'node rfline',
                      'attach rfline portc7 rfdata']
        for i in range(2):
            level = (self.robot >> i) & 1
            data = f'1, {level}'
            if self._switch_later:
                data += f', {self._switch_later[0]}, {(self._switch_later[1] >> i) & 1}'
            lines += ['stimulus asynchronous_stimulus', f'initial_state {level}', 'start_cycle 0',
                      f'{{ {data} }}', f'name dip{i}', 'end',
                      f'node dipnode{i}', f'attach dipnode{i} portb{i} dip{i}']
        for k, pin in enumerate(self._pins):
            # Short names relative to gpsim's working directory: this gpsim mangles longer
            # file names given to FileRecorder, and the recorder writes nothing unless its
            # 'digital' attribute is set explicitly.
            lines += [f'module load FileRecorder rec{k}', f'rec{k}.file = "p{k}.txt"',
                      f'rec{k}.digital = true',
                      f'node pinnode{k}', f'attach pinnode{k} {pin} rec{k}.pin']
        lines += self._setup
        if self._logs:
            lines.append('log on w.log')
            lines += [f'log w {r}' for r in self._logs]
        now = 0       # gpsim starts at cycle 0
        for k, (cycle, regs) in enumerate(self._samples):
            if cycle > now:   # a cycle break at the cycle it is already at would never fire
                lines += [f'break c {cycle}', 'run']
                now = cycle
            lines += [*self._commands.get(k, []), *regs]
        # gpsim does not flush its files on quit: close them by switching the recorders to
        # spare files and turning the log off.
        lines += [f'rec{k}.file = "z{k}.txt"' for k in range(len(self._pins))]
        if self._logs:
            lines.append('log off')
        lines += [f'symbol harness_end = "{END_MARKER}"', 'harness_end', 'quit', '']
        return '\n'.join(lines)

    def run(self, timeout: float = 120.0) -> Result:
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
            writes = _parse_log(work / 'w.log') if self._logs else []
            pins = {pin: _parse_recording(work / f'p{k}.txt') for k, pin in enumerate(self._pins)}
        return Result(samples, [c for c, _ in self._samples], writes, pins, out)


_VALUE = re.compile(r'(\w+) = 0x([0-9a-fA-F]+)\s*$')


def _error_context(out: str) -> str:
    lines = out.splitlines()
    i = next(k for k, line in enumerate(lines) if 'ERROR' in line)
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


_LOG_CYCLE = re.compile(r'0x([0-9A-Fa-f]{16}) p16f877 ')
_LOG_WRITE = re.compile(r'Wrote: 0x([0-9A-Fa-f]+) to (\w+)\(0x[0-9A-Fa-f]+\)')


def _parse_log(path: pathlib.Path) -> list[Write]:
    """gpsim's log: a line starting with the 16-digit cycle, then `Wrote: ... to reg(addr)`."""
    writes, cycle = [], None
    if not path.exists():
        raise RuntimeError(f'gpsim wrote no log {path.name}')
    for line in path.read_text(errors='replace').splitlines():
        m = _LOG_CYCLE.search(line)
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
        raise RuntimeError(f'gpsim wrote no recording {path.name}')
    rows = [line.split() for line in path.read_text().splitlines() if line.strip()]
    changes = []
    for k in range(0, len(rows) - 1, 2):
        (c1, d), (c2, _v) = rows[k], rows[k + 1]
        if c1 != c2 or d not in ('0', '1'):
            raise RuntimeError(f'unexpected FileRecorder rows {rows[k]} {rows[k + 1]}')
        changes.append((int(c1), int(d)))
    return changes


# ---------------------------------------------------------------- reading the motors back
# INTERFACES.md, Firmware: left motor PWM on CCP1 with direction RD0 (forward) / RD1
# (backward); right motor PWM on CCP2 with RD2 / RD3. Duty is power/10 of the PWM's full
# scale, which for Timer2 is 4 * (PR2 + 1) ten-bit counts.

@dataclasses.dataclass(frozen=True)
class Wheel:
    counts: int          # 10-bit duty
    forward: bool
    backward: bool
    full_scale: int

    def check(self, want: int, moving_direction: int = 0) -> str | None:
        """None if this wheel does what a signed command `want` (-10..10) asks, else why not.
        moving_direction: the way's direction for this wheel (+1/-1/0); with want == 0 a
        moving way may leave that one direction pin set (INTERFACES.md, RF link)."""
        target = abs(want) * self.full_scale / 10
        if abs(self.counts - target) > 1:
            return f'duty {self.counts}/{self.full_scale}, want {target:g} (command {want})'
        if self.forward and self.backward:
            return 'both direction pins high'
        if want > 0 and not (self.forward and not self.backward):
            return f'command {want} but direction pins fwd={self.forward} back={self.backward}'
        if want < 0 and not (self.backward and not self.forward):
            return f'command {want} but direction pins fwd={self.forward} back={self.backward}'
        if want == 0:
            allowed = {(False, False)}
            if moving_direction > 0:
                allowed.add((True, False))
            elif moving_direction < 0:
                allowed.add((False, True))
            if (self.forward, self.backward) not in allowed:
                return f'stopped wheel has fwd={self.forward} back={self.backward}'
        return None


def motors(regs: dict[str, int]) -> tuple[Wheel, Wheel]:
    """(left, right) from sampled or replayed portd, ccpr1l, ccp1con, ccpr2l, ccp2con, pr2."""
    full = 4 * (regs['pr2'] + 1)
    d = regs['portd']
    left = Wheel((regs['ccpr1l'] << 2) | ((regs['ccp1con'] >> 4) & 3), bool(d & 1), bool(d & 2),
                 full)
    right = Wheel((regs['ccpr2l'] << 2) | ((regs['ccp2con'] >> 4) & 3), bool(d & 4), bool(d & 8),
                  full)
    return left, right


def motors_stopped(regs: dict[str, int]) -> bool:
    """INTERFACES.md: a stopped motor has both direction pins low and duty 0."""
    left, right = motors(regs)
    return (regs['portd'] & 0x0F) == 0 and left.counts == 0 and right.counts == 0


def check_motors(regs: dict[str, int], left: int, right: int,
                 directions: tuple[int, int] = (0, 0)) -> str | None:
    lw, rw = motors(regs)
    for name, wheel, want, dirn in (('left', lw, left, directions[0]),
                                    ('right', rw, right, directions[1])):
        why = wheel.check(want, dirn)
        if why:
            return f'{name} wheel: {why}'
    return None


MOTOR_REGS = ('portd', 'ccpr1l', 'ccp1con', 'ccpr2l', 'ccp2con')


def replay(writes: list[Write], pr2: int,
           on: str = 'frames_ok') -> list[tuple[int, dict[str, int]]]:
    """Replays logged writes to the motor registers and returns (cycle, registers) at every
    write to `on` (the firmware's good-frame counter; its first write is the reset clear)."""
    state = {'portd': 0, 'ccpr1l': 0, 'ccp1con': 0, 'ccpr2l': 0, 'ccp2con': 0, 'pr2': pr2}
    out = []
    for w in writes:
        if w.reg in state:
            state[w.reg] = w.value
        elif w.reg == on:
            out.append((w.cycle, dict(state)))
    return out
