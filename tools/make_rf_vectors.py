#!/usr/bin/env python3
"""Writes src/soccer_msgs_py/soccer_msgs_py/data/rf_vectors.json.

The expected wheel commands are written out here from the prose of INTERFACES.md (RF link),
independently of the codec's table, so the vectors check the table too.
"""
import json
import pathlib
import random

U = 0x55
OUT = (pathlib.Path(__file__).resolve().parent.parent
       / 'src/soccer_msgs_py/soccer_msgs_py/data/rf_vectors.json')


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


def packet(*triples: tuple[int, int, int], pre: int = 3) -> list[int]:
    out = [U] * pre
    for robot, way, power in triples:
        out += [40 + robot, way, power]
    return out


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
    # Packets: one preamble, then up to three triples (thesis 2.1.2, 2.3). Each good triple
    # counts on its own; a bad byte drops its triple and the rest of the packet.
    a, b, c = (0, 8, 10), (1, 4, 3), (2, 6, 2)
    add('packet of two triples', packet(a, b), [ok(*a), ok(*b)])
    add('packet of three triples', packet(a, b, c), [ok(*a), ok(*b), ok(*c)])
    add('packet of three triples, robots 2 0 1', packet(c, a, b), [ok(*c), ok(*a), ok(*b)])
    add('packet of three triples after five preamble bytes', packet(b, c, a, pre=5),
        [ok(*b), ok(*c), ok(*a)])
    for robot in range(3):
        for pos in range(3):
            others = [(r, 9 - r, r + 1) for r in range(3) if r != robot]
            mine = (robot, 7, 4)
            ts = others[:pos] + [mine] + others[pos:]
            add(f'robot {robot} in position {pos + 1} of three', packet(*ts),
                [ok(*t) for t in ts])
    add('repeated address: both triples, in order', packet((0, 8, 10), (0, 2, 3)),
        [ok(0, 8, 10), ok(0, 2, 3)])
    add('one robot three times', packet((1, 8, 1), (1, 8, 2), (1, 8, 3)),
        [ok(1, 8, 1), ok(1, 8, 2), ok(1, 8, 3)])
    add('a fourth triple is not part of the packet', packet(a, b, c) + [40, 5, 0],
        [ok(*a), ok(*b), ok(*c)])
    add('a fourth triple, then a packet', packet(a, b, c) + [41, 5, 0] + packet((1, 9, 9)),
        [ok(*a), ok(*b), ok(*c), ok(1, 9, 9)])
    add('packet cut short after an address', packet(a) + [41], [ok(*a)])
    add('packet cut short after a way', packet(a) + [41, 4], [ok(*a)])
    add('packet cut short, then a packet (0x55 as power starts its preamble)',
        packet(a) + [41, 4] + packet(c), [ok(*a), ok(*c)])
    add('packet cut short by two 0x55 only', packet(a) + [41, 4, U, U, 42, 6, 2], [ok(*a)])
    add('bad way in the second triple: the rest of the packet ignored',
        packet(a) + [41, 0, 3, 42, 6, 2], [ok(*a)])
    add('bad power in the second triple', packet(a) + [41, 8, 11, 42, 6, 2], [ok(*a)])
    add('bad power 255 in the third triple', packet(a, b) + [42, 6, 255], [ok(*a), ok(*b)])
    add('address 43 ends the packet', packet(a) + [43, 8, 1, 42, 6, 2], [ok(*a)])
    add('address where the second way should be', packet(a) + [41, 42, 6, 2], [ok(*a)])
    add('bad byte in the first triple: nothing', [U, U, U, 40, 12, 5, 41, 8, 8], [])
    add('bad byte inside, then the next packet', packet(a) + [41, 0, 3] + packet(c),
        [ok(*a), ok(*c)])
    add('a lone 0x55 after a triple ends the packet', packet(a) + [U, 41, 8, 8], [ok(*a)])
    add('two packets back to back', packet(a, b) + packet(c, a), [ok(*a), ok(*b), ok(*c), ok(*a)])
    add('bytes right after a triple that form a triple are one', packet(a) + [41, 8, 8],
        [ok(*a), ok(1, 8, 8)])
    add('noise between packets', packet(a, b) + [7, 200, U, U, 41, 8, 8, 3, 0, 255]
        + packet(c), [ok(*a), ok(*b), ok(*c)])
    add('noise with an address and a full preamble inside',
        packet(c) + [0, 41, 8, 8, U, U, U, 12, 40, 1, 1] + packet(b, a),
        [ok(*c), ok(*b), ok(*a)])
    # Random packets of 1..3 triples with random noise between them. The noise holds no 0x55
    # (no accidental preamble) and starts with a byte that is not an address (it ends the
    # packet before it), so exactly the packets written here are accepted.
    rnd = random.Random(19)
    for k in range(6):
        data, frames = [], []
        for j in range(12):
            n = rnd.randint(1, 3)
            ts = [(rnd.randrange(3), rnd.randint(1, 9), rnd.randint(0, 10)) for _ in range(n)]
            if j == 11:  # the last packet names every robot: each one runs at the end
                ts = [(r, rnd.randint(1, 9), rnd.randint(0, 10)) for r in rnd.sample(range(3), 3)]
            data += packet(*ts, pre=rnd.choice([3, 3, 4, 7]))
            frames += [ok(*t) for t in ts]
            if j < 11:
                noise = [rnd.choice([0, 9, 11, 39, 43, 200, 255])]
                noise += [x for x in (rnd.randrange(256) for _ in range(rnd.randrange(12)))
                          if x != U]
                data += noise
        add(f'random packets with noise between them {k}', data, frames)
    doc = {
        'description': 'RF test vectors: a byte stream in, the address/way/power triples a '
                       'receiver accepts out (a thesis frame is a packet of one triple), with '
                       'the signed wheel commands (-10..10, 0 = duty 0) each sets. Read by '
                       'the codec, simulator receiver and firmware tests. Made by '
                       'tools/make_rf_vectors.py.',
        'vectors': vs,
    }
    OUT.write_text(json.dumps(doc, indent=1) + '\n')
    print(f'{len(vs)} vectors -> {OUT}')


if __name__ == '__main__':
    main()
