#!/usr/bin/env python3
"""Writes src/soccer_msgs_py/soccer_msgs_py/data/rf_vectors.json.

The expected wheel commands are written out here from the prose of INTERFACES.md (RF link),
independently of the codec's table, so the vectors check the table too.
"""
import json
import pathlib
import random

U = 0x55
OUT = pathlib.Path(__file__).resolve().parent.parent / 'src/soccer_msgs_py/soccer_msgs_py/data/rf_vectors.json'


def expected_wheels(way: int, p: int) -> tuple[int, int]:
    return {
        8: (p, p),          # forward
        2: (-p, -p),        # backward
        4: (-p, p),         # turn left on the spot
        6: (p, -p),         # turn right on the spot
        7: (p, 10),         # forward left: left wheel at power, right full
        9: (10, p),         # forward right: right wheel at power, left full
        5: (0, 0),          # stop
        1: (-p, -10),       # backward left: mirror of 7
        3: (-10, -p),       # backward right: mirror of 9
    }[way]


def frame(robot: int, way: int, power: int, pre: int = 3) -> list[int]:
    return [U] * pre + [40 + robot, way, power]


def ok(robot: int, way: int, power: int) -> dict:
    left, right = expected_wheels(way, power)
    return {'robot': robot, 'way': way, 'power': power, 'left': left, 'right': right}


def main() -> None:
    vs = []

    def add(name, data, frames):
        vs.append({'name': name, 'bytes': list(data), 'frames': frames})

    add('thesis example UUU [40] [4] [10]', frame(0, 4, 10), [ok(0, 4, 10)])
    for robot in range(3):
        for way in range(1, 10):
            for power in (0, 1, 5, 10):
                add(f'robot {robot} way {way} power {power}', frame(robot, way, power),
                    [ok(robot, way, power)])
    add('five preamble bytes', frame(1, 8, 7, pre=5), [ok(1, 8, 7)])
    add('two preamble bytes only', frame(0, 8, 10, pre=2), [])
    add('no preamble', [40, 8, 10], [])
    add('address 43 (robot 3) rejected', [U, U, U, 43, 8, 10], [])
    add('address 39 rejected', [U, U, U, 39, 8, 10], [])
    add('address 0 rejected', [U, U, U, 0, 8, 10], [])
    add('way 0 rejected', [U, U, U, 40, 0, 10], [])
    add('way 10 rejected', [U, U, U, 40, 10, 10], [])
    add('way 5 power 11 rejected', [U, U, U, 40, 5, 11], [])
    add('power 255 rejected', [U, U, U, 41, 8, 255], [])
    add('truncated frame', [U, U, U, 40, 8], [])
    add('garbage then frame', [0, 255, 17, 40, 8, 10, 3] + frame(2, 9, 4), [ok(2, 9, 4)])
    add('bad frame then good frame', [U, U, U, 40, 12, 5] + frame(0, 2, 6), [ok(0, 2, 6)])
    add('two frames back to back', frame(0, 8, 10) + frame(1, 4, 3), [ok(0, 8, 10), ok(1, 4, 3)])
    add('new preamble inside a frame (bad way 0x55 starts it)',
        [U, U, U, 40] + frame(1, 8, 10), [ok(1, 8, 10)])
    add('0x55 as power starts the next preamble',
        [U, U, U, 40, 8, U, U, U, 42, 6, 2], [ok(2, 6, 2)])
    add('0x55 as bad power with too few after it',
        [U, U, U, 40, 8, U, U, 42, 6, 2], [])
    add('frame bytes that are not a preamble', [U, 40, 8, 10, U, U, 40, 8, 10], [])
    add('address byte where the way should be', [U, U, U, 40, 41, 8, 10], [])
    rnd = random.Random(2400)
    junk = [rnd.randrange(256) for _ in range(200)]
    junk = [b for b in junk if b != U]  # keep the burst free of accidental preambles
    add('long garbage burst then a frame', junk + frame(1, 7, 1), [ok(1, 7, 1)])
    doc = {
        'description': 'RF test vectors: a byte stream in, the frames a receiver accepts out, with '
                       'the signed wheel commands (-10..10, 0 = duty 0) each frame sets. Read by '
                       'the codec, simulator receiver and firmware tests. Made by '
                       'tools/make_rf_vectors.py.',
        'vectors': vs,
    }
    OUT.write_text(json.dumps(doc, indent=1) + '\n')
    print(f'{len(vs)} vectors -> {OUT}')


if __name__ == '__main__':
    main()
