"""The simulator's controls the console's buttons use: /sim/pause, /sim/reset, /sim/place_ball."""
from __future__ import annotations

import pytest
from rosutil import spin_until


@pytest.fixture
def sim(ros_context):
    from geometry_msgs.msg import PointStamped
    from rclpy.parameter import Parameter
    from std_msgs.msg import Bool, Empty

    from soccer_console.node import LATCHED
    from soccer_msgs_py import topics
    from soccer_msgs_py.node_runner import make_executor
    from soccer_msgs_py.qos import RELIABLE
    from soccer_sim.node import SimNode
    node = SimNode(context=ros_context, parameter_overrides=[
        Parameter('rf_port', value=0), Parameter('noise', value=0.0),
        Parameter('real_time_factor', value=1.0)])
    from rclpy.node import Node
    ctl = Node('console_probe', context=ros_context)
    pubs = {'pause': ctl.create_publisher(Bool, topics.SIM_PAUSE, LATCHED),
            'reset': ctl.create_publisher(Empty, topics.SIM_RESET, RELIABLE),
            'place': ctl.create_publisher(PointStamped, topics.SIM_PLACE_BALL, RELIABLE)}
    ex = make_executor(ros_context)
    ex.add_node(node)
    ex.add_node(ctl)
    yield node, pubs, ex
    ex.shutdown()
    node.destroy_node()
    ctl.destroy_node()


def test_pause_holds_sim_time_and_resume_goes_on(sim):
    from std_msgs.msg import Bool
    node, pubs, ex = sim
    assert spin_until(ex, lambda: node.world.time > 0.2, timeout=20.0)
    pubs['pause'].publish(Bool(data=True))
    assert spin_until(ex, lambda: node.paused, timeout=10.0)
    held = node.world.time
    frames = node.frames
    spin_until(ex, lambda: False, timeout=0.5)
    assert node.world.time == held and node.frames == frames
    pubs['pause'].publish(Bool(data=False))
    assert spin_until(ex, lambda: node.world.time > held + 0.2, timeout=20.0)


def test_place_ball_puts_it_at_rest_on_the_field_and_reset_is_the_kickoff(sim):
    from std_msgs.msg import Bool, Empty

    from soccer_msgs_py import convert
    from soccer_sim.world import KICKOFF_HOME
    node, pubs, ex = sim
    pubs['pause'].publish(Bool(data=True))   # nothing moves it while we look
    assert spin_until(ex, lambda: node.paused, timeout=10.0)
    pubs['place'].publish(convert.point_to_msg((0.4, -0.3), convert.ns_to_stamp(0)))
    assert spin_until(ex, lambda: node.world.ball_position == pytest.approx((0.4, -0.3)),
                      timeout=10.0)
    assert node.world.ball_velocity == (0.0, 0.0)
    pubs['place'].publish(convert.point_to_msg((5.0, 0.1), convert.ns_to_stamp(0)))
    edge = node.world.config.field.half_length - node.world.config.ball.radius
    assert spin_until(ex, lambda: node.world.ball_position == pytest.approx((edge, 0.1)),
                      timeout=10.0)
    node.world.place_robot('home', 1, 0.5, 0.5, 1.0)
    pubs['reset'].publish(Empty())
    assert spin_until(ex, lambda: node.world.ball_position == (0.0, 0.0), timeout=10.0)
    x, y, _ = KICKOFF_HOME[1]
    p = node.world.home_poses()[1]
    assert abs(p.x - x) < 0.02 and abs(p.y - y) < 0.02   # kickoff jitter is 1 cm
