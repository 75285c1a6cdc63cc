#!/usr/bin/env python3
"""Mutation check of the firmware tests: each mutant is robot.asm with one deliberate bug;
the firmware tests must fail on every one of them.

    .venv/bin/python firmware/mutants.py [NAME ...]

Each mutant is built and tested in its own copy of firmware/ and the gpsim tests
under a temporary directory; the working tree is never changed. Takes a few minutes.
"""
from __future__ import annotations

import pathlib
import shutil
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent

MUTANTS = [
    ('preamble count wraps at 256',
     '        btfss   STATUS, C\n        incf    rx_preamble, F\n        goto    isr_poll\n'
     'rx_not_preamble',
     '        nop\n        incf    rx_preamble, F\n        goto    isr_poll\nrx_not_preamble'),
    ('runs 90 ms', '(RF_TIMEOUT_MS *', '((RF_TIMEOUT_MS - 10) *'),
    ('obeys every robot',
     '        goto    isr_poll                ; for another robot: changes nothing', '        nop'),
    ('bad 0x55 does not start a preamble',
     '        btfsc   STATUS, Z\n        incf    rx_preamble, F\n        goto    isr_poll\n\n'
     '; A byte without',
     '        btfsc   STATUS, Z\n        nop\n        goto    isr_poll\n\n; A byte without'),
    ('way 9 rejected', 'sublw   RF_WAY_MAX - RF_WAY_MIN ', 'sublw   RF_WAY_MAX - RF_WAY_MIN - 1 '),
    ('power 11 accepted', 'movlw   RF_MAX_POWER + 1', 'movlw   RF_MAX_POWER + 2'),
    ('LED never toggles', '        xorwf   PORTB, F', '        iorwf   PORTB, W'),
    ('stop leaves direction pins', 'motors_stop\n        clrf    PORTD',
     'motors_stop\n        nop'),
    ('right wheel never full', 'btfsc   entry, WT_RIGHT_FULL', 'btfsc   entry, 7'),
    ('watchdog not cleared', 'idle\n        clrwdt', 'idle\n        nop'),
    ('bad byte restarts the run time', '\nrx_bad\n        clrf    rx_state',
     '\nrx_bad\n        bcf     T1CON, TMR1ON\n        clrf    TMR1H\n'
     '        bsf     T1CON, TMR1ON\n'
     '        clrf    rx_state'),
    ('left duty from the right table', '        movwf   CCPR1L\n', '        movwf   CCPR2L\n'),
    ('one triple per packet', 'movwf   rx_state                ; room for another', 'nop ;'),
    ('a fourth triple accepted', 'movlw   RF_PACKET_MAX\n', 'movlw   RF_PACKET_MAX + 1\n'),
    ('the byte that ends a packet is lost',
     'clrf    rx_state                ; rx_preamble is 0 since the power byte\n'
     '        goto    rx_want_address',
     'clrf    rx_state\n        goto    isr_poll'),
]


def run(name: str, old: str, new: str, tmp: pathlib.Path) -> tuple[bool, str]:
    d = tmp / name.replace(' ', '_')
    (d / 'tests' / 'firmware').mkdir(parents=True)
    shutil.copytree(ROOT / 'firmware', d / 'firmware',
                    ignore=shutil.ignore_patterns('build', '__pycache__'))
    # the gpsim tests only (the table/build tests need a git checkout and do not run the chip)
    for f in ('conftest.py', 'test_firmware.py', 'test_firmware_fuzz.py'):
        shutil.copy(ROOT / 'tests' / 'firmware' / f, d / 'tests' / 'firmware' / f)
    shutil.copy(ROOT / 'pytest.ini', d / 'pytest.ini')
    asm = d / 'firmware/robot.asm'
    text = asm.read_text()
    if text.count(old) != 1:
        return False, 'mutation does not apply (robot.asm changed?)'
    asm.write_text(text.replace(old, new))
    p = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-x', '-p', 'no:cacheprovider',
                        'tests'],
                       cwd=d, capture_output=True, text=True)
    first = next((ln for ln in p.stdout.splitlines() if ln.startswith(('FAILED', 'ERROR'))), '')
    return p.returncode != 0, first or p.stdout.strip().splitlines()[-1]


def main(argv: list[str]) -> int:
    survivors = 0
    with tempfile.TemporaryDirectory(prefix='fw-mutants-') as tmp:
        for name, old, new in MUTANTS:
            if argv and name not in argv:
                continue
            killed, why = run(name, old, new, pathlib.Path(tmp))
            survivors += not killed
            print(f'{"killed " if killed else "SURVIVED"} {name:36s} {why}', flush=True)
    return 1 if survivors else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
