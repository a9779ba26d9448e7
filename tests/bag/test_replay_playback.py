"""The player's schedule (pure): rate, loop, offset/duration, filters, pause/step/seek/set_rate."""

import pytest
from bag_testdata import gait_like_bag

from wbrd_bag.bag_reader import read_messages
from wbrd_bag.playback import Playback, parse_remap, select


@pytest.fixture(scope="module")
def msgs(tmp_path_factory):
    return list(
        read_messages(gait_like_bag(tmp_path_factory.mktemp("b") / "g", 40, ("joint_states", "reference")))
    )


def _due_times(pb, horizon=100.0, dt=0.001):
    """Run the schedule with a simulated clock: (now, message) for each message."""
    out, now = [], 0.0
    pb.begin(now)
    while not pb.done and now < horizon:
        d = pb.delay(now)
        if d is not None and d <= 1e-12:
            out.append((now, pb.pop()))
            continue
        now += dt if d is None else max(d, 1e-9)
    return out


def test_rate_scales_the_recorded_spacing(msgs):
    jm = select(msgs, topics="joint_states$")
    for rate in (1.0, 4.0):
        times = [t for t, _ in _due_times(Playback(jm, rate=rate))]
        assert len(times) == 40
        assert times[-1] == pytest.approx(39 * 0.05 / rate, abs=1e-6)


def test_select_offset_duration_topics_exclude(msgs):
    sel = select(msgs, topics="joint_states|reference", exclude="reference", start_offset=0.5, duration=1.0)
    assert {m.topic for m in sel} == {"/wbrd/joint_states"}
    assert len(sel) == 21  # k = 10 .. 30
    with pytest.raises(ValueError, match="topics"):
        select(msgs, topics="[")
    assert parse_remap("/a:=/b, /c:=/d") == {"/a": "/b", "/c": "/d"}
    with pytest.raises(ValueError):
        parse_remap("/a=/b")


def test_pause_step_seek_set_rate(msgs):
    jm = select(msgs, topics="joint_states$")
    pb = Playback(jm, paused=True)
    pb.begin(0.0)
    assert pb.delay(0.0) is None and pb.bag_time(5.0) == jm[0].log_time
    stepped = [pb.step(1.0) for _ in range(3)]
    assert [m.log_time for m in stepped] == [m.log_time for m in jm[:3]]
    assert pb.bag_time(2.0) == jm[2].log_time
    pb.seek(1.0, 3.0)
    pb.set_rate(2.0, 3.0)
    pb.resume(10.0)
    assert pb.delay(10.0) == pytest.approx(0.0, abs=1e-9)  # the message at 1.0 s is due at once
    assert pb.pop().log_time == jm[20].log_time
    assert pb.delay(10.0) == pytest.approx(0.05 / 2.0)
    pb.pause(10.01)
    assert pb.delay(11.0) is None
    with pytest.raises(ValueError):
        pb.seek(99.0, 11.0)
    with pytest.raises(ValueError):
        pb.set_rate(0.0, 11.0)


def test_loop(msgs):
    jm = select(msgs, topics="joint_states$", duration=0.2)
    pb = Playback(jm, loop=True)
    got = _due_times(pb, horizon=1.0)
    assert pb.loops >= 3 and len(got) >= 4 * len(jm)
    first = [m.log_time for _, m in got[: len(jm)]]
    assert [m.log_time for _, m in got[len(jm) : 2 * len(jm)]] == first
