"""wbrd_bridge.admission: which actuations the bridge forwards (stale, from the future, not
advancing, the stream restart after a gap or a refusal run), as a pure core. The bounds are
the configuration's (config/bridge.yaml) and hand-picked stamps on either side of them."""

from wbrd_bridge.admission import NS, Admission, AdmissionConfig
from wbrd_bridge.params import BridgeParams
from wbrd_common import config as cfg
from wbrd_common import typed_config as tc

CFG = AdmissionConfig(max_age=0.2, future_tolerance=0.1, stream_gap=0.5, refusal_run=3)
T0 = 1_800_000_000 * NS  # a wall-clock stamp, ns


def ns(s: float) -> int:
    return T0 + int(round(s * NS))


def test_the_config_file_sets_the_bounds():
    p = tc.build(BridgeParams, cfg.load_param_file(cfg.config_dir() / "bridge.yaml", "wbrd_bridge"))
    assert (p.max_actuation_age, p.future_tolerance, p.stream_gap, p.refusal_run) == (0.2, 0.1, 0.5, 3)
    # stale before the bridge's own command time-out would go safe, and before the board's 0.25 s watchdog
    assert p.max_actuation_age <= p.command_timeout


def test_fresh_advancing_stream_is_admitted_and_the_first_restarts_it():
    a = Admission(CFG)
    v = a.judge(ns(0.0), ns(0.03), 10.0)
    assert v.admit and v.restart and abs(v.age - 0.03) < 1e-9
    for k in range(1, 40):  # 20 Hz, 30 ms pipeline latency
        v = a.judge(ns(0.05 * k), ns(0.05 * k + 0.03), 10.0 + 0.05 * k)
        assert v.admit and not v.restart
    assert a.restarts == 1 and a.refused == {"stale": 0, "future": 0, "not_advancing": 0}


def test_age_bounds_on_either_side():
    a = Admission(CFG)
    assert a.judge(ns(0.0), ns(0.199), 0.0).admit
    v = a.judge(ns(0.05), ns(0.251), 0.05)
    assert not v.admit and v.kind == "stale" and "0.201 s old" in v.reason
    assert a.judge(ns(0.3), ns(0.201), 0.1).admit  # 0.099 s ahead: within the tolerance
    v = a.judge(ns(0.5), ns(0.399), 0.15)
    assert not v.admit and v.kind == "future" and "0.101 s ahead" in v.reason


def test_a_stamp_that_does_not_advance_is_refused():
    a = Admission(CFG)
    assert a.judge(ns(1.0), ns(1.0), 0.0).admit
    v = a.judge(ns(1.0), ns(1.01), 0.01)  # the same stamp again (duplicate / replay)
    assert not v.admit and v.kind == "not_advancing"
    v = a.judge(ns(0.95), ns(1.02), 0.02)  # older, still fresh (an interleaved second publisher)
    assert not v.admit and v.kind == "not_advancing"
    assert a.judge(ns(1.05), ns(1.06), 0.03).admit


def test_a_backlog_is_never_forwarded():
    """The issue's attack: delivery stalls 10 s while the controller publishes at 20 Hz, then
    the backlog arrives within ~43 ms. Every stale one is refused; the first fresh one
    restarts the stream (the refusal run) and any older one queued behind it is refused."""
    a = Admission(CFG)
    for k in range(20):
        assert a.judge(ns(0.05 * k), ns(0.05 * k + 0.01), 0.05 * k).admit
    t_release = 0.05 * 19 + 10.0
    backlog = [0.05 * k for k in range(20, 20 + 200)]  # 10 s of actuations, in order
    admitted = []
    for i, st in enumerate(backlog):
        v = a.judge(ns(st), ns(t_release + 0.0002 * i), t_release + 0.0002 * i)
        if v.admit:
            admitted.append((st, v.restart))
    # only actuations stamped within max_age of the release time pass, the first as a restart
    assert admitted and all(t_release - st <= 0.2 + 0.05 for st, _ in admitted)
    assert admitted[0][1] and a.refused["stale"] == len(backlog) - len(admitted)
    # an older one queued behind the restart: refused
    v = a.judge(ns(admitted[0][0] - 0.05), ns(t_release + 0.05), t_release + 0.05)
    assert not v.admit and v.kind in ("not_advancing", "stale")


def test_the_stream_restarts_after_a_gap_even_when_the_stamp_goes_back():
    """A restarted controller or a twin reset to t = 0: after stream_gap s (steady clock)
    without an admission, the first fresh actuation is the new baseline whatever its stamp."""
    a = Admission(CFG)
    assert a.judge(ns(5.0), ns(5.0), 100.0).admit
    assert not a.judge(ns(1.0), ns(1.0), 100.4).admit  # within the gap: not advancing
    v = a.judge(ns(1.0), ns(1.0), 100.6)  # 0.6 s > stream_gap since the last admission
    assert v.admit and v.restart and a.restarts == 2
    assert not a.judge(ns(0.99), ns(1.0), 100.61).admit  # older than the new baseline


def test_a_refusal_run_restarts_the_stream():
    a = Admission(CFG)
    assert a.judge(ns(5.0), ns(5.0), 0.0).admit
    for i in range(3):  # refusal_run = 3 refusals in a row (here: from the future)
        assert not a.judge(ns(9.0), ns(1.0), 0.01 * i).admit
    v = a.judge(ns(1.0), ns(1.0), 0.04)  # behind the last admitted stamp, fresh: restarts
    assert v.admit and v.restart
