"""Two machines (issue 17): the stack split over two network namespaces joined by a veth pair.

Host A ("camera PC"): simulator and vision. Host B: planner, strategy and RF bridge, the
bridge on the simulator's radio port across the link (socket://<A>:7424, the simulator's RF
server bound to A's address only). Each host has its own network, its own /dev/shm (so Fast
DDS's shared memory cannot carry anything between them), its own hostname and machine id:
DDS must discover and deliver over UDP across the link, configured as docs/deployment.md says
(ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, the project's Fast DDS profile).

Needs root and `ip`, `nsenter`, `unshare`, `ss` (tools/run-tests runs as root inside its own
network namespace; the namespaces made here are nested in it).
"""
from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from soccer_bringup.config import MatchConfig, child_specs, match_env
from soccer_msgs_py.topics import RF_PORT

pytestmark = [pytest.mark.slow, pytest.mark.timeout(600)]

TOOLS = ('ip', 'nsenter', 'unshare', 'ss', 'mount')
if os.geteuid() != 0 or not all(shutil.which(t) for t in TOOLS):
    pytest.skip('needs root and ' + ', '.join(TOOLS) + ' to make two network namespaces',
                allow_module_level=True)

NET, NET2 = '10.213.77', '10.213.78'   # private /24s: the link; host b's when routed
PLAY_S = 12.0                  # simulated seconds watched once the strategy answers

# Runs on host A: counts what crosses the link both ways, over PLAY_S simulated seconds from
# the strategy's first answer (host B), and prints it as one JSON line.
WATCHER = textwrap.dedent('''
    import json, math, sys, time
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseArray
    from std_msgs.msg import UInt8MultiArray
    from soccer_msgs_py import qos, topics
    play, timeout = float(sys.argv[1]), float(sys.argv[2])
    ctx = Context(); rclpy.init(context=ctx)
    n = Node('two_hosts_watcher', context=ctx)
    got = {'truth': [], 'status': 0, 'commands': 0, 'rf_status': 0}
    t0 = []
    def truth(m):
        t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        if t0 and t <= t0[0] + play:
            got['truth'].append((t, [(p.position.x, p.position.y) for p in m.poses[1:4]]))
    def status(m):
        got['status'] += 1
        if not t0 and got['truth_any']:
            t0.append(got['truth_any'][-1])
    got['truth_any'] = []
    n.create_subscription(PoseArray, topics.SIM_GROUND_TRUTH,
                          lambda m: (got['truth_any'].append(m.header.stamp.sec
                                     + m.header.stamp.nanosec * 1e-9), truth(m)),
                          qos.SENSOR_SUB)
    n.create_subscription(DiagnosticArray, topics.STRATEGY_STATUS, status, qos.SENSOR_SUB)
    n.create_subscription(UInt8MultiArray, topics.robot_command(0),
                          lambda m: got.__setitem__('commands', got['commands'] + 1),
                          qos.RELIABLE)
    n.create_subscription(DiagnosticArray, topics.RF_STATUS,
                          lambda m: got.__setitem__('rf_status', got['rf_status'] + 1),
                          qos.RELIABLE)
    ex = SingleThreadedExecutor(context=ctx); ex.add_node(n)
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        ex.spin_once(timeout_sec=0.05)
        if t0 and got['truth_any'] and got['truth_any'][-1] >= t0[0] + play:
            break
    tr = got['truth']
    moved = (max(math.dist(a, b) for a, b in zip(tr[0][1], tr[-1][1])) if len(tr) > 1
             else 0.0)
    path = [sum(max(math.dist(a, b) for a, b in zip(p[1], q[1])) for p, q in zip(tr, tr[1:]))]
    print(json.dumps({'started': bool(t0), 'frames': len(tr), 'status': got['status'],
                      'commands': got['commands'], 'rf_status': got['rf_status'],
                      'moved_m': moved, 'path_m': path[0],
                      'sim_s': (tr[-1][0] - tr[0][0]) if len(tr) > 1 else 0.0}), flush=True)
    ex.shutdown(); n.destroy_node(); rclpy.try_shutdown(context=ctx)
''')


def _run(*argv: str) -> None:
    subprocess.run(argv, check=True, capture_output=True, text=True, timeout=30)


class Host:
    """A network namespace plus one process holding a private mount (/dev/shm, machine id) and
    UTS namespace, which every process of this host joins with nsenter."""

    def __init__(self, name: str, tmp: Path) -> None:
        self.name = name
        self.dev = ''                # its end of the link, set once made
        machine_id = tmp / f'{name}.machine-id'
        machine_id.write_text(secrets.token_hex(16) + '\n')
        _run('ip', 'netns', 'add', name)
        bind_id = (f'mount --bind {machine_id} /etc/machine-id && '
                   if Path('/etc/machine-id').exists() else '')
        self.holder = subprocess.Popen(
            ['ip', 'netns', 'exec', name, 'unshare', '--mount', '--uts', '--propagation',
             'private', 'sh', '-c',
             f'mount -t tmpfs -o size=256m tmpfs /dev/shm && {bind_id}hostname {name} && '
             'echo ready && exec sleep 100000'],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.holder.stdout.readline()
        if line.strip() != 'ready':
            raise RuntimeError(f'host {name}: {self.holder.stderr.read()}')

    def argv(self, argv: list[str]) -> list[str]:
        return ['nsenter', '-t', str(self.holder.pid), '-n', '-m', '-u', '--', *argv]

    def run(self, *argv: str) -> str:
        return subprocess.run(self.argv(list(argv)), check=True, capture_output=True,
                              text=True, timeout=30).stdout

    def close(self) -> None:
        self.holder.kill()
        self.holder.wait()
        subprocess.run(['ip', 'netns', 'delete', self.name], capture_output=True)


def _link(x: Host, x_addr: str, y: Host, y_addr: str, tag: str) -> None:
    """A veth pair between hosts x and y, with an address on each end (a /24)."""
    vx, vy = f'sc{x.name[7]}{y.name[7]}{tag}', f'sc{y.name[7]}{x.name[7]}{tag}'
    _run('ip', 'link', 'add', vx, 'type', 'veth', 'peer', 'name', vy)
    for host, dev, addr in ((x, vx, x_addr), (y, vy, y_addr)):
        _run('ip', 'link', 'set', dev, 'netns', host.name)
        host.run('ip', 'link', 'set', 'lo', 'up')
        host.run('ip', 'addr', 'add', f'{addr}/24', 'dev', dev)
        host.run('ip', 'link', 'set', dev, 'up')
        host.dev = host.dev or dev


@pytest.fixture(params=['one_link', 'routed'])
def two_hosts(request, tmp_path):
    """Hosts a and b. 'one_link': one veth pair, a private /24 (a LAN): it carries DDS's
    multicast discovery. 'routed': each host on its own /24, a router between them (as a
    camera PC on the wired network and a laptop on Wi-Fi): no multicast crosses, so each
    names the other in ROS_STATIC_PEERS."""
    tag = f'{os.getpid() % 100000}'
    hosts: dict = {'mode': request.param}
    try:
        for h in ('a', 'b') if request.param == 'one_link' else ('a', 'b', 'r'):
            try:
                hosts[h] = Host(f'soccer-{h}-{tag}', tmp_path)
            except subprocess.CalledProcessError as e:  # root without CAP_SYS_ADMIN, say
                pytest.skip(f'cannot make a network namespace here: {e.stderr.strip()}')
        a, b = hosts['a'], hosts['b']
        if request.param == 'one_link':
            hosts['addr'] = {'a': f'{NET}.1', 'b': f'{NET}.2'}
            _link(a, hosts['addr']['a'], b, hosts['addr']['b'], tag)
            for h in (a, b):
                # A LAN host's default route carries DDS's multicast discovery (239.255.0.1);
                # this link has no default route, so multicast gets one of its own.
                h.run('ip', 'route', 'add', '224.0.0.0/4', 'dev', h.dev)
        else:
            r = hosts['r']
            hosts['addr'] = {'a': f'{NET}.1', 'b': f'{NET2}.2'}
            _link(a, hosts['addr']['a'], r, f'{NET}.254', tag)
            _link(b, hosts['addr']['b'], r, f'{NET2}.254', tag)
            r.run('sysctl', '-qw', 'net.ipv4.ip_forward=1')
            a.run('ip', 'route', 'add', 'default', 'via', f'{NET}.254')
            b.run('ip', 'route', 'add', 'default', 'via', f'{NET2}.254')
        yield hosts
    finally:
        for h in hosts.values():
            if isinstance(h, Host):
                h.close()


def _deployment_env(domain: int, peer: str | None) -> dict[str, str]:
    """What docs/deployment.md sets on each machine: the domain, SUBNET discovery, and with
    no multicast on the network the other machine's address as a static peer."""
    env = match_env(domain)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'
    env.pop('ROS_STATIC_PEERS', None)
    if peer:
        env['ROS_STATIC_PEERS'] = peer
    return env


def _rx_bytes(host: Host) -> int:
    return int(host.run('cat', f'/sys/class/net/{host.dev}/statistics/rx_bytes'))


def test_a_match_split_over_two_hosts(two_hosts, tmp_path, ros_domain):
    a, b, addr = two_hosts['a'], two_hosts['b'], two_hosts['addr']
    static = two_hosts['mode'] == 'routed'
    assert a.run('hostname').strip() != b.run('hostname').strip()
    envs = {h: _deployment_env(ros_domain, addr['b' if h is a else 'a'] if static else None)
            for h in (a, b)}
    env = envs[a]
    profile = Path(env['FASTRTPS_DEFAULT_PROFILES_FILE']).read_text()
    # The profile adds a bigger shared-memory segment; it must keep UDP and pin no interface.
    assert '<type>UDPv4</type>' in profile and 'interfaceWhiteList' not in profile
    specs = {s.name: s.argv for s in child_specs(MatchConfig(opponent='idle', seed=1), RF_PORT)}
    sim = [arg.replace('start_image_subscribers:=2', 'start_image_subscribers:=1')
           .replace('start_clock_subscribers:=5', 'start_clock_subscribers:=4')
           for arg in specs['sim']] + ['-p', f'rf_host:={addr["a"]}']
    bridge = [arg.replace(f'port:=socket://127.0.0.1:{RF_PORT}',
                          f'port:=socket://{addr["a"]}:{RF_PORT}') for arg in specs['rf_bridge']]
    assert f'port:=socket://{addr["a"]}:{RF_PORT}' in bridge
    plan = [(a, 'sim', sim), (a, 'vision', specs['vision']), (b, 'planner', specs['planner']),
            (b, 'strategy', specs['strategy']), (b, 'rf_bridge', bridge)]
    procs: dict[str, subprocess.Popen] = {}
    logs = contextlib.ExitStack()   # the children's log files, closed once they have ended
    try:
        for host, name, argv in plan:
            log = logs.enter_context(open(tmp_path / f'{name}.log', 'w'))  # noqa: SIM115
            procs[name] = subprocess.Popen(host.argv(argv), env=envs[host], stdout=log,
                                           stderr=subprocess.STDOUT)
        rx0 = _rx_bytes(a), _rx_bytes(b)
        watcher = subprocess.run(
            a.argv([sys.executable, '-c', WATCHER, str(PLAY_S), '240']), env=envs[a],
            capture_output=True, text=True, timeout=300)
        rx = _rx_bytes(a) - rx0[0], _rx_bytes(b) - rx0[1]
        # The radio link while it plays: the bridge (B) connected to the sim's port on A.
        sockets = a.run('ss', '-tn', 'state', 'established', f'( sport = :{RF_PORT} )')
        listening = a.run('ss', '-tln', f'( sport = :{RF_PORT} )')
        dead = {n: p.returncode for n, p in procs.items() if p.poll() is not None}
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(2)
        codes = {}
        for n, p in procs.items():
            try:
                codes[n] = p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                codes[n] = p.wait()
        logs.close()
    text = {n: (tmp_path / f'{n}.log').read_text(errors='replace')[-1500:] for n in procs}
    assert not dead, (dead, text)
    lines = [ln for ln in watcher.stdout.splitlines() if ln.startswith('{')]
    assert lines, (watcher.stdout, watcher.stderr[-2000:], text)
    r = json.loads(lines[-1])
    print(f'two hosts ({two_hosts["mode"]}):', r, f'link bytes in: A {rx[0]}, B {rx[1]}')
    assert r['started'], ('the strategy (host B) never answered on host A', r, text)
    # Frames counted on A over PLAY_S simulated seconds, at the camera's 25 Hz.
    assert r['sim_s'] >= PLAY_S - 0.1 and r['frames'] >= 0.9 * 25 * PLAY_S, r
    assert r['status'] >= 0.8 * 25 * PLAY_S, r          # B -> A: the strategy's status
    assert r['commands'] > 0 and r['rf_status'] > 0, r  # B -> A: commands and the bridge
    # The robots on A move on the commands sent from B over the radio port.
    assert r['moved_m'] > 0.10, r
    assert f'{addr["a"]}:{RF_PORT}' in listening and f'0.0.0.0:{RF_PORT}' not in listening
    assert f'{addr["a"]}:{RF_PORT}' in sockets and f'{addr["b"]}:' in sockets, sockets
    # Vision's answers (A -> B) and the commands and statuses (B -> A) crossed the link: the
    # two hosts share no shared memory, so it was UDP over the veth pairs.
    assert rx[0] > 100_000 and rx[1] > 100_000, rx
    assert set(codes.values()) <= {0}, (codes, text)
