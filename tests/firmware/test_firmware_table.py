"""The firmware's generated table and its build: one table, a clean build, a real-board config.

The table checks read the committed way_table.inc back (its retlw values) and compare it with
the Python codec and with the prose of INTERFACES.md, so a generator bug cannot hide.
"""
from __future__ import annotations

import pathlib
import re
import shutil
import subprocess
import sys

import pytest

from soccer_msgs_py import rf_protocol as rf

ROOT = pathlib.Path(__file__).resolve().parents[2]
FIRMWARE = ROOT / 'firmware'
sys.path.insert(0, str(FIRMWARE))
import gen_way_table  # noqa: E402
import gpsim_harness as gh  # noqa: E402

INC = FIRMWARE / 'way_table.inc'


def _retlw_table(label: str) -> list[int]:
    """The retlw operands after `label` up to the next label, as the assembler reads them."""
    lines = INC.read_text().splitlines()
    start = lines.index(label) + 1
    values = []
    for line in lines[start:]:
        code = line.split(';')[0].strip()
        if not code:
            continue
        if not line.startswith(' '):
            break
        m = re.fullmatch(r"retlw\s+(0x[0-9A-Fa-f]+|D'(\d+)')", code)
        if m:
            values.append(int(m.group(2)) if m.group(2) else int(m.group(1), 16))
    return values


def test_committed_table_is_in_sync_with_rf_table_json():
    assert INC.read_text() == gen_way_table.render(gen_way_table.load_table()), \
        'firmware/way_table.inc is stale: run python3 firmware/gen_way_table.py'
    assert subprocess.run([sys.executable, str(FIRMWARE / 'gen_way_table.py'), '--check']).returncode == 0


def test_generator_check_notices_a_stale_file(tmp_path, monkeypatch):
    stale = tmp_path / 'way_table.inc'
    stale.write_text(INC.read_text().replace('retlw   0x05', 'retlw   0x06', 1))
    monkeypatch.setattr(gen_way_table, 'OUT', stale)
    assert gen_way_table.main(['--check']) == 1


def test_inc_constants_match_the_codec():
    text = INC.read_text()

    def const(name: str) -> int:
        m = re.search(rf"^{name}\s+EQU\s+(?:D'(\d+)'|0x([0-9A-Fa-f]+))", text, re.M)
        assert m, name
        return int(m.group(1)) if m.group(1) else int(m.group(2), 16)

    assert const('RF_BAUD') == rf.BAUD == 2400
    assert const('RF_PREAMBLE') == rf.PREAMBLE_BYTE == 0x55
    assert const('RF_PREAMBLE_MIN') == rf.PREAMBLE_MIN == 3
    assert const('RF_ADDRESS_BASE') == rf.ADDRESS_BASE == 40
    assert const('RF_MAX_ROBOTS') == rf.MAX_ROBOTS == 3
    assert const('RF_MAX_POWER') == rf.MAX_POWER == 10
    assert const('RF_TIMEOUT_MS') == round(rf.TIMEOUT_S * 1000) == 100
    assert (const('RF_WAY_MIN'), const('RF_WAY_MAX')) == (1, 9)


def test_inc_tables_give_the_codec_wheels_for_every_way_and_power():
    ways = _retlw_table('way_lookup')
    duty_hi = _retlw_table('duty_high')
    duty_con = _retlw_table('duty_ccpcon')
    assert len(ways) == 10 and len(duty_hi) == 11 and len(duty_con) == 11
    pr2 = int(re.search(r"^PWM_PR2\s+EQU\s+D'(\d+)'", INC.read_text(), re.M).group(1))
    # Emulate apply_frame in robot.asm on the table bytes, then read the result back the way
    # the gpsim tests read the chip.
    for way in range(1, 10):
        for power in range(11):
            e = ways[way]
            regs = {'portd': e & 0x0F, 'pr2': pr2}
            for side, dirs, full_bit, lo, con in (('left', 0x03, 4, 'ccpr1l', 'ccp1con'),
                                                  ('right', 0x0C, 5, 'ccpr2l', 'ccp2con')):
                p = 10 if e & (1 << full_bit) else power
                if not e & dirs:
                    p = 0
                regs[lo], regs[con] = duty_hi[p], duty_con[p]
                assert duty_con[p] & 0x0F == 0x0C          # every value keeps PWM mode
            left, right = rf.wheels(way, power)
            moving = tuple((w > 0) - (w < 0) for w in rf.wheels(way, 10))
            assert gh.check_motors(regs, left, right, moving) is None, (way, power)


def test_inc_tables_match_interfaces_prose():
    # INTERFACES.md, RF link, in words: 8 forward, 2 backward, 4 left on the spot, 6 right,
    # 7 forward left (left at power, right full), 9 its mirror, 5 stop, 1/3 backward mirrors.
    RD0, RD1, RD2, RD3, LFULL, RFULL = 1, 2, 4, 8, 16, 32
    want = {8: RD0 | RD2, 2: RD1 | RD3, 4: RD1 | RD2, 6: RD0 | RD3, 7: RD0 | RD2 | RFULL,
            9: RD0 | RD2 | LFULL, 5: 0, 1: RD1 | RD3 | RFULL, 3: RD1 | RD3 | LFULL}
    ways = _retlw_table('way_lookup')
    assert {w: ways[w] for w in range(1, 10)} == want


def _hex_words(path: pathlib.Path) -> dict[int, int]:
    """Intel HEX (inhx32) -> {word address: 14-bit word}."""
    mem, base = {}, 0
    for line in path.read_text().split():
        raw = bytes.fromhex(line[1:])
        assert sum(raw) & 0xFF == 0, 'bad hex checksum'
        n, addr, kind, data = raw[0], (raw[1] << 8) | raw[2], raw[3], raw[4:4 + raw[0]]
        if kind == 4:
            base = ((data[0] << 8) | data[1]) << 16
        elif kind == 0:
            for k in range(0, n, 2):
                mem[(base + addr + k) // 2] = data[k] | (data[k + 1] << 8)
    return mem


@pytest.fixture(scope='module')
def clean_build(tmp_path_factory):
    """The firmware built from a copy of the committed sources only (as in a clean clone)."""
    if shutil.which('gpasm') is None or shutil.which('make') is None:
        pytest.skip('gpasm (gputils) or make not installed: tools/setup installs them as root')
    tmp = tmp_path_factory.mktemp('clone')
    git = subprocess.run(['git', 'ls-files', 'firmware'], cwd=ROOT, capture_output=True, text=True)
    if git.returncode == 0 and git.stdout.split():
        for rel in git.stdout.split():       # exactly what a clone would have
            dst = tmp / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(ROOT / rel, dst)
    else:                                    # not a git checkout: the sources without build/
        shutil.copytree(FIRMWARE, tmp / 'firmware', ignore=shutil.ignore_patterns('build', '__pycache__'))
    assert (tmp / 'firmware/robot.asm').exists()
    p = subprocess.run(['make', '-C', str(tmp / 'firmware')], capture_output=True, text=True, timeout=120)
    return tmp / 'firmware', p


def test_clean_build_succeeds_without_warnings(clean_build):
    fw, p = clean_build
    assert p.returncode == 0, p.stdout + p.stderr
    log = (fw / 'build/gpasm.log').read_text()
    assert 'Warning' not in log and 'Message' not in log and 'Error' not in log, log
    assert (fw / 'build/robot.hex').stat().st_size > 0 and (fw / 'build/robot.cod').exists()


def test_build_fails_on_a_warning(clean_build, tmp_path):
    fw, _ = clean_build
    broken = tmp_path / 'fw'
    shutil.copytree(fw, broken, ignore=shutil.ignore_patterns('build'))
    asm = broken / 'robot.asm'
    # A literal too wide for 8 bits assembles (gpasm Warning 202, "Argument out of range"),
    # so only the Makefile's rule can stop it.
    asm.write_text(asm.read_text().replace('idle\n', 'idle\n        movlw   0x1FF\n', 1))
    p = subprocess.run(['make', '-C', str(broken)], capture_output=True, text=True, timeout=120)
    assert 'Warning' in p.stdout + p.stderr, p.stdout + p.stderr
    assert p.returncode != 0 and not (broken / 'build/robot.hex').exists()


def test_config_word_is_for_a_real_board(clean_build):
    fw, p = clean_build
    assert p.returncode == 0
    cfg = _hex_words(fw / 'build/robot.hex')[0x2007]
    # PIC16F877 datasheet, configuration word (bits of 0x2007):
    assert cfg & 0b11 == 0b01, 'FOSC: XT oscillator for the 4 MHz crystal'
    assert cfg & (1 << 2), 'WDTE: watchdog on (cleared by the main loop)'
    assert not cfg & (1 << 3), 'PWRTE (active low): power-up timer on'
    assert cfg & (1 << 6), 'BODEN: brown-out reset on'
    assert not cfg & (1 << 7), 'LVP off: RB3 is plain I/O, programming needs HV on MCLR'
    assert cfg & (1 << 8), 'CPD off'
    assert cfg & (1 << 11), 'DEBUG off: RB6/RB7 are I/O (RB7 is the LED)'
    assert cfg & 0x3030 == 0x3030, 'CP off: the chip can be read back and reflashed'
