"""soccer-rf-bridge: /robot_N/command out on the 2400-baud RF link (thesis 2.1.2, 2.3, 4.3.1).

Thin node: parameters, subscriptions, a timer on the node's ROS clock and /rf/status. What goes
on the air and when is decided by `scheduler.LinkScheduler`; the port is `port.SerialLink`.
On the way out (SIGINT, SIGTERM, a runner destroying it) every robot gets stop triples.
"""
from __future__ import annotations

import math
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from std_msgs.msg import Bool, UInt8MultiArray

from soccer_msgs_py import convert, qos, topics
from soccer_msgs_py import rf_protocol as rf
from soccer_msgs_py.node_runner import StartupError, declare, run_node
from soccer_msgs_py.topics import NodeName

from .port import SerialLink
from .scheduler import DEFAULT_MAX_GAP_S, LinkScheduler, default_lead, percentile

DEFAULT_PORT = 'socket://127.0.0.1:7424'  # the simulator's receiver (INTERFACES.md, RF link)
# Packets: their commands reach the robots sooner (bench/bench_rf_link.py, docs/rf_bridge.md).
DEFAULT_FORMAT = rf.FrameFormat.PACKED
# The scheduler's timer: one write per tick; with packets a triple time, so each next triple
# is chosen while the one before it is on the air.
DEFAULT_TICK = {rf.FrameFormat.THESIS: rf.FRAME_TIME_S, rf.FrameFormat.PACKED: rf.TRIPLE_TIME_S}
# A command is repeated this long after it arrived: commands come with every image (40 ms),
# so a dead strategy or vision stops the wheels within about 0.06 s + a frame + the image
# period (docs/rf_bridge.md).
DEFAULT_MAX_AGE_S = 0.06
# Longest wall time spent sending the stop triples on the way out.
FINAL_STOP_WAIT_S = 1.0


class RfBridgeNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__(NodeName.RF_BRIDGE.value, **kwargs)
        self.port_name = str(declare(self, 'port', DEFAULT_PORT,
                                     'serial device (/dev/ttyUSB0) or pyserial URL (socket://h:p)'))
        baud = int(declare(self, 'baud', rf.BAUD, 'bits per second, 8N1 (thesis 2.3: 2400)'))
        fmt_name = str(declare(self, 'frame_format', DEFAULT_FORMAT.value,
                               'thesis (UUU + one robot) or packed (UUU + up to three robots)'))
        try:
            self.frame_format = rf.FrameFormat(fmt_name)
        except ValueError:
            raise StartupError(f'parameter frame_format must be thesis or packed, '
                               f'got {fmt_name!r}') from None
        robot_ids = declare(self, 'robot_ids', [0, 1, 2], 'robots this bridge commands')
        if not robot_ids:  # `robot_ids:=[]` comes as None
            raise StartupError('parameter robot_ids must name at least one robot (0..2), '
                               'got []')
        robot_ids = list(robot_ids)
        max_age = float(declare(self, 'max_age', DEFAULT_MAX_AGE_S,
                                'seconds a command is repeated after it arrived; then stop frames'))
        max_gap = float(declare(self, 'max_gap', DEFAULT_MAX_GAP_S,
                                'longest planned time between two triples to one robot (s); '
                                'always within the robots\' 100 ms less the measured jitter'))
        stop_frames = int(declare(self, 'stop_frames', 3, 'stop frames sent before falling silent'))
        burst = int(declare(self, 'burst_frames', 2,
                            'most frames of saved wire time written at once (late ticks)'))
        tick = float(declare(self, 'tick_period', DEFAULT_TICK[self.frame_format],
                             'scheduler timer period (s), ROS clock: one write per tick'))
        backoff = float(declare(self, 'reconnect_max', 0.25,
                                'longest wait between reopen tries (s)'))
        status_period = float(declare(self, 'status_period', 1.0, '/rf/status period (s)'))

        if not self.port_name:
            raise StartupError('parameter port is empty')
        if baud <= 0:
            raise StartupError(f'parameter baud must be positive, got {baud}')
        if tick <= 0 or status_period <= 0:
            raise StartupError('tick_period and status_period must be positive')
        lead = default_lead(self.frame_format, tick) * rf.BAUD / baud
        try:
            self.sched = LinkScheduler(robot_ids, baud=baud, max_age=max_age, max_gap=max_gap,
                                       stop_frames=stop_frames, burst_frames=burst, lead=lead,
                                       frame_format=self.frame_format, tick=tick)
        except ValueError as e:
            raise StartupError(str(e)) from None
        self.link = SerialLink(self.port_name, baud, backoff, log=self._log)
        self.reconnects = 0
        self.commands_in = 0    # commands received, valid or not (a runner's frame count)

        # Every addressable robot's topic, so a command for a robot outside robot_ids is
        # rejected with a warning rather than ignored silently.
        # Taken serialized: the two data bytes are all the bridge reads.
        self._subs = [self.create_subscription(
            UInt8MultiArray, topics.robot_command(r),
            lambda d, r=r: self._on_command(r, convert.cdr_to_command_bytes(d)),
            qos.RELIABLE, raw=True)
            for r in sorted(set(range(rf.MAX_ROBOTS)) | set(self.sched.robot_ids))]
        # LATCHED gets a latched value from a publisher that started first; RELIABLE matches
        # a volatile publisher too (a transient-local reader would not). Repeats are no-ops.
        for profile in (qos.LATCHED, qos.RELIABLE):
            self.create_subscription(Bool, topics.STOP, self._on_stop, profile)
        self.status_pub = self.create_publisher(DiagnosticArray, topics.RF_STATUS, qos.RELIABLE)
        self.timer = self.create_timer(tick, self._tick)
        self.status_timer = self.create_timer(status_period, self._publish_status)
        self._t_status = self._now()
        self.link.service(self._now())
        self.get_logger().info(
            f'RF bridge on {self.port_name} at {baud} baud, {self.frame_format.value} frames, '
            f'for robots {list(self.sched.robot_ids)}')

    # --- helpers -----------------------------------------------------------------------------
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _log(self, level: str, text: str) -> None:
        # Separate call sites: rclpy ties a severity to each.
        if level == 'warn':
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)

    @property
    def connected(self) -> bool:
        """Whether the port is open (for runners that wait for it before playing)."""
        if not self.link.connected:
            self.link.collect(self._now())
        return self.link.connected

    # --- inputs ------------------------------------------------------------------------------
    def _on_command(self, robot: int, data: bytes) -> None:
        self.commands_in += 1
        now = self._now()
        why = self.sched.command(robot, data, now)
        if why is not None:
            self.get_logger().warning(f'rejected: {why}', throttle_duration_sec=1.0)
        # Frames go out on the timer's ticks only, so they stay on the 25 ms grid.

    def _on_stop(self, msg: Bool) -> None:
        now = self._now()
        if bool(msg.data) != self.sched.stopped:
            state = 'on: stopping every robot' if msg.data else 'off'
            self.get_logger().info(f'/soccer/stop {state}')
        self.sched.set_stop(bool(msg.data), now)

    # --- output ------------------------------------------------------------------------------
    def _tick(self) -> None:
        now = self._now()
        self.link.service(now)
        if self.link.just_connected:
            self.link.just_connected = False
            if self.link.opens > 1:
                self.reconnects += 1
            self.sched.link_reset(now)
        self._pump(now)

    def _pump(self, now: float) -> None:
        if not self.link.connected:
            return
        self.link.flush(now)
        if self.link.busy():
            return  # the OS is not taking bytes: do not queue stale frames behind them
        for packet in self.sched.poll_packets(now):
            self.link.write(packet.data, now)
            if not self.link.connected:
                break

    # --- status ------------------------------------------------------------------------------
    def _publish_status(self) -> None:
        now = self._now()
        w = self.sched.take_stats(now)
        span = now - max(w.t0, self._t_status)
        self._t_status = now
        if span <= 0:
            return
        pacer = self.sched.pacer
        bytes_per_s = w.bytes / span
        values = {
            'port': self.port_name,
            'connected': str(self.link.connected),
            'bytes_per_s': f'{bytes_per_s:.1f}',
            'frame_format': self.frame_format.value,
            'frames_per_s': f'{w.frames / span:.1f}',
            'packets_per_s': f'{w.packets / span:.1f}',
            'triples_per_packet': f'{w.frames / w.packets:.2f}' if w.packets else 'nan',
            'plan_margin_ms': _ms(max(self.sched.margin, self.sched.tick_excess)),
            'link_use': f'{bytes_per_s * pacer.byte_time:.3f}',
            'changes': str(w.changes),
            'stop_frames': str(w.stops),
            'rejects': str(self.sched.rejects),
            'reconnects': str(self.reconnects),
            'port_failures': str(self.link.failures),
            'stopped': str(self.sched.stopped),
        }
        ages_all: list[float] = []
        worst_gap = 0.0
        for r in self.sched.robot_ids:
            st = self.sched.robots[r]
            gaps, ages = w.gaps.get(r, []), w.ages.get(r, [])
            ages_all += ages
            worst_gap = max([worst_gap] + gaps)
            values[f'robot_{r}_live'] = str(st.live)
            values[f'robot_{r}_refresh_max_ms'] = _ms(max(gaps) if gaps else math.nan)
            values[f'robot_{r}_refresh_mean_ms'] = _ms(sum(gaps) / len(gaps) if gaps else math.nan)
            values[f'robot_{r}_age_median_ms'] = _ms(percentile(ages, 50))
            values[f'robot_{r}_age_p95_ms'] = _ms(percentile(ages, 95))
            values[f'robot_{r}_command'] = '' if st.cmd is None else f'{st.cmd[0]},{st.cmd[1]}'
        values['age_median_ms'] = _ms(percentile(ages_all, 50))
        values['age_p95_ms'] = _ms(percentile(ages_all, 95))
        values['refresh_max_ms'] = _ms(worst_gap if worst_gap > 0 else math.nan)
        if not self.link.connected:
            level, text = DiagnosticStatus.ERROR, f'port {self.port_name} not open'
        elif worst_gap > self.sched.max_gap + 0.005:
            level, text = DiagnosticStatus.WARN, f'a refresh took {worst_gap * 1000:.0f} ms'
        else:
            level, text = DiagnosticStatus.OK, f'{bytes_per_s:.0f} B/s'
        status = DiagnosticStatus(level=level, name='rf_bridge', message=text,
                                  hardware_id=self.port_name,
                                  values=[KeyValue(key=k, value=v) for k, v in values.items()])
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.status_pub.publish(msg)

    def send_final_stops(self) -> None:
        """Stop triples to every robot, paced on wall time (the ROS clock may no longer
        move), and time for them to leave the port; then the port may close."""
        if not self.link.connected or all(st.on_air is None for st in self.sched.robots.values()):
            return
        t0, base = time.monotonic(), self._now()
        self.sched.stop_all(base)
        while self.link.connected and time.monotonic() - t0 < FINAL_STOP_WAIT_S:
            now = base + time.monotonic() - t0
            self._pump(now)
            if not self.sched.pending(now):
                break
            time.sleep(self.sched.tick / 2.0)
        now = base + time.monotonic() - t0
        self.link.flush(now)
        # What a real UART still holds goes out at the baud rate.
        time.sleep(min(FINAL_STOP_WAIT_S, max(0.0, self.sched.pacer.uart_free - now)))

    def destroy_node(self) -> None:
        try:
            self.send_final_stops()
        finally:
            self.link.close()
            super().destroy_node()


def _ms(seconds: float) -> str:
    return 'nan' if not math.isfinite(seconds) else f'{seconds * 1000:.1f}'


def main() -> None:
    sys.exit(run_node(RfBridgeNode))
