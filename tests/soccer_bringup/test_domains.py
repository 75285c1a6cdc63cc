"""ROS domains claimed per process: two runs started together never share one."""
from __future__ import annotations

import subprocess
import sys
import textwrap

from soccer_bringup import config

LOW, HIGH = 201, 206     # a corner of the id space no test run uses otherwise


def _other_process(code: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, '-c', textwrap.dedent(code)],
                            stdout=subprocess.PIPE, stdin=subprocess.PIPE, text=True)


def test_a_claimed_domain_is_refused_to_another_process_until_released():
    d = config.claim_domains(1, LOW, HIGH)[0]
    try:
        assert config.claim_domain(d)     # again in the same process: still ours
        p = _other_process(f'from soccer_bringup import config; print(config.claim_domain({d}))')
        assert p.communicate(timeout=60)[0].strip() == 'False'
    finally:
        config.release_domain(d)
    p = _other_process(f'from soccer_bringup import config; print(config.claim_domain({d}))')
    assert p.communicate(timeout=60)[0].strip() == 'True'


def test_runs_started_together_get_different_domains():
    """Three processes each claim one domain of the same range at once and hold it until
    told to go: no two get the same (looking at the DDS ports alone, all would get LOW)."""
    code = f'''
        import sys
        from soccer_bringup import config
        print(config.claim_domains(1, {LOW}, {HIGH})[0], flush=True)
        sys.stdin.readline()
    '''
    procs = [_other_process(code) for _ in range(3)]
    try:
        got = [int(p.stdout.readline()) for p in procs]
    finally:
        for p in procs:
            p.communicate('go\n', timeout=60)
    assert len(set(got)) == 3 and all(LOW <= d <= HIGH for d in got)


def test_free_domain_holds_what_it_returns():
    d = config.free_domain(low=LOW, high=HIGH)
    try:
        assert LOW <= d <= HIGH and not config.domain_in_use(d)
        p = _other_process(f'from soccer_bringup import config; print(config.claim_domain({d}))')
        assert p.communicate(timeout=60)[0].strip() == 'False'
    finally:
        config.release_domain(d)
