"""wbrd_player: plays a recorded bag back onto the graph, rosbag-style (thin node; the
schedule is :mod:`wbrd_bag.playback`).

Publishes each selected message (still serialized) on its topic, spaced as recorded (log
time) and scaled by ``rate``, with the QoS it was recorded with (``offered_qos_profiles``;
``qos_overrides`` file to change; volatile topics get a deep history so bursts never
overwrite samples). Options (config/recorder.yaml ``wbrd_player``; the graph script's
``--rate --loop --start-offset --duration --topics --exclude --remap --start-paused --clock
--wait-for``): see :class:`wbrd_bag.params.PlayerParams`.

Start. The player waits for exactly the subscribers it is told to wait for (``wait_for``,
at most ``wait_timeout`` s, then exits 4 naming what is missing) — never just "any":

* ``topic:NAME`` / ``topic:NAME=N``: topic NAME (as played, after remapping) has >= 1 / N subscribers;
* ``node:NAME``: node NAME subscribes to at least one played topic;
* ``node:NAME=all``: node NAME subscribes to every played topic (the recorder).

Matching is checked on the publisher's side; reliable samples published after that are
delivered even if the subscriber's side matches later (the writer keeps them until
acknowledged), and before exiting the player waits until every reliable sample is acknowledged.

Services (private): ``~/pause``, ``~/resume``, ``~/toggle_paused``, ``~/play_next``
(std_srvs/Trigger; play_next publishes one message while paused), ``~/set_rate``
(wbrd_interfaces/SetRate), ``~/seek`` (wbrd_interfaces/Seek: offset s from the first message).

``clock``: publish ``/clock`` from the bag's time (``clock_frequency`` Hz and at every
message), so nodes with ``use_sim_time`` run on the replayed time; the recorded ``/clock``
is then not replayed. Exits 0 when done (never with ``loop``).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Dict, List, Optional

import yaml
from rclpy.node import Node

from wbrd_common import ros as wros
from wbrd_common.config import ConfigError
from wbrd_common.contract import QoSSpec
from wbrd_interfaces.srv import Seek, SetRate

from .bag_reader import read_messages
from .params import PlayerParams
from .playback import Playback, parse_remap, select
from .raw_topics import IGNORED, import_type

EXIT_WAIT_TIMEOUT = 4


def recorded_qos(offered: str) -> QoSSpec:
    """The first profile of a recorded ``offered_qos_profiles`` (default: reliable, volatile, 10)."""
    try:
        prof = (yaml.safe_load(offered) or [{}])[0]
    except (yaml.YAMLError, IndexError, TypeError):
        prof = {}
    rel = "best_effort" if str(prof.get("reliability", "reliable")) in ("best_effort", "2") else "reliable"
    dur = (
        "transient_local"
        if str(prof.get("durability", "volatile")) in ("transient_local", "1")
        else "volatile"
    )
    return QoSSpec(rel, dur, max(int(prof.get("depth", 10) or 10), 1))


def parse_wait_for(text: str) -> List[tuple]:
    """``"node:wbrd_recorder=all, topic:joint_states=2"`` -> [(kind, name, count|'all')]."""
    out = []
    for item in (s.strip() for s in text.split(",")):
        if not item:
            continue
        kind, _, rest = item.partition(":")
        name, _, n = rest.partition("=")
        if kind not in ("topic", "node") or not name:
            raise ValueError(f"wait_for entry {item!r}: expected topic:NAME[=N] or node:NAME[=all]")
        if kind == "node":
            if n not in ("", "all"):
                raise ValueError(f"wait_for entry {item!r}: a node takes '=all' or nothing")
            out.append((kind, name, n or 1))
        else:
            if n and not n.isdigit():
                raise ValueError(f"wait_for entry {item!r}: N must be a whole number")
            out.append((kind, name, int(n or 1)))
    return out


def _compatible(pub, reader_info) -> bool:
    """Can ``pub``'s QoS match the discovered reader's (ROS 2 request-vs-offered rules)?"""
    w, r = wros.qos_spec(pub.qos_profile), wros.qos_spec(reader_info.qos_profile)
    if r.durability == "transient_local" and w.durability != "transient_local":
        return False
    return not (r.reliability == "reliable" and w.reliability != "reliable")


class Player(Node):
    def __init__(self):
        super().__init__("wbrd_player")
        p, _ = wros.declare_typed(self, PlayerParams)
        self.cfg: PlayerParams = p
        if not p.bag or not Path(p.bag).exists():
            raise ConfigError(f"wbrd_player: parameter 'bag' must name a recorded bag, got {p.bag!r}")
        try:
            self.remap = parse_remap(p.remap)
            self.wait_for = parse_wait_for(p.wait_for)
            ignored = set(IGNORED) | ({"/clock"} if p.clock else set())
            msgs = select(
                list(read_messages(Path(p.bag))),
                p.topics,
                p.exclude,
                p.start_offset,
                p.duration,
                tuple(ignored),
            )
            self.playback = Playback(msgs, rate=p.rate, loop=p.loop, paused=p.start_paused)
            overrides = self._qos_overrides(p.qos_overrides)
        except ValueError as exc:
            raise ConfigError(f"wbrd_player: {exc}") from None
        self._pubs: Dict[str, object] = {}
        self._reliable: List[object] = []
        for m in msgs:
            if m.topic in self._pubs:
                continue
            out = self.out_topic(m.topic)
            spec = overrides.get(m.topic) or overrides.get(out) or recorded_qos(m.qos)
            q = wros.qos_profile(
                QoSSpec(
                    spec.reliability,
                    spec.durability,
                    spec.depth if spec.durability == "transient_local" else max(spec.depth, 1000),
                )
            )
            pub = self.create_publisher(import_type(m.type), out, q)
            self._pubs[m.topic] = pub
            if spec.reliability == "reliable":
                self._reliable.append(pub)
        self._clock_pub = None
        if p.clock:
            from rosgraph_msgs.msg import Clock

            self._clock_cls = Clock
            self._clock_pub = self.create_publisher(Clock, "/clock", wros.qos("/clock"))
        from std_srvs.srv import Trigger

        for name, cb in (
            ("pause", self._srv_pause),
            ("resume", self._srv_resume),
            ("toggle_paused", self._srv_toggle),
            ("play_next", self._srv_next),
        ):
            self.create_service(Trigger, f"~/{name}", cb)
        self.create_service(SetRate, "~/set_rate", self._srv_rate)
        self.create_service(Seek, "~/seek", self._srv_seek)
        self.get_logger().info(
            f"playing {len(msgs)} messages on {len(self._pubs)} topics from {p.bag}"
            f" (rate {p.rate}, loop {p.loop}, paused {p.start_paused}, clock {p.clock})"
        )

    def out_topic(self, topic: str) -> str:
        return self.remap.get(topic, topic)

    def _qos_overrides(self, path: str) -> Dict[str, QoSSpec]:
        """``{topic: {reliability, durability, depth}}`` from a YAML file ('' = none)."""
        if not path:
            return {}
        try:
            data = yaml.safe_load(Path(path).read_text()) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise ValueError(f"qos_overrides {path}: {exc}") from None
        out = {}
        for topic, prof in data.items():
            if not isinstance(prof, dict):
                raise ValueError(f"qos_overrides {path}: {topic} must map to reliability/durability/depth")
            out[topic] = QoSSpec(
                str(prof.get("reliability", "reliable")),
                str(prof.get("durability", "volatile")),
                int(prof.get("depth", 10)),
            )
        return out

    # ------------------------------------------------------------------ waiting
    def _missing(self) -> List[str]:
        """The wait_for entries not yet satisfied (publisher-side matching)."""
        missing = []
        pubs = {self.resolve_topic_name(self.out_topic(t)): p for t, p in self._pubs.items()}
        played = list(pubs)
        # a subscription counts only where its QoS can match ours (a transient-local reader
        # does not match a volatile writer, a reliable one not a best-effort writer)
        subs = {
            t: [i for i in self.get_subscriptions_info_by_topic(t) if _compatible(pubs[t], i)] for t in played
        }
        for kind, name, n in self.wait_for:
            if kind == "topic":
                topic = self.resolve_topic_name(name)
                have = len(self.get_subscriptions_info_by_topic(topic))
                if have < n:
                    missing.append(f"topic {topic} ({have}/{n} subscribers)")
            else:
                node = name.rsplit("/", 1)[-1]
                hits = [t for t in played if any(i.node_name == node for i in subs[t])]
                if (n == "all" and len(hits) < len(played)) or not hits:
                    missing.append(f"node {name} (subscribed to {len(hits)}/{len(played)} played topics)")
        return missing

    def wait(self, executor) -> Optional[str]:
        """Block until every wait_for entry holds; the reason if ``wait_timeout`` passed first."""
        deadline = time.monotonic() + self.cfg.wait_timeout
        while True:
            missing = self._missing()
            if not missing:
                return None
            if time.monotonic() >= deadline:
                return f"waited {self.cfg.wait_timeout:g} s for: " + "; ".join(missing)
            executor.spin_once(timeout_sec=0.05)

    # ------------------------------------------------------------------ playing
    def _publish(self, m) -> None:
        if self._clock_pub is not None:
            self._publish_clock(m.log_time)
        self._pubs[m.topic].publish(m.data)  # type: ignore[attr-defined]  # (rclpy Publisher)

    def _publish_clock(self, ns: int) -> None:
        msg = self._clock_cls()
        msg.clock.sec, msg.clock.nanosec = int(ns // 1_000_000_000), int(ns % 1_000_000_000)
        self._clock_pub.publish(msg)

    def play(self, executor) -> None:
        pb = self.playback
        pb.begin(time.monotonic())
        clock_dt = 1.0 / self.cfg.clock_frequency
        next_clock = time.monotonic()
        last_log = time.monotonic()
        while not pb.done:
            now = time.monotonic()
            if self._clock_pub is not None and now >= next_clock:
                self._publish_clock(pb.bag_time(now))
                next_clock = now + clock_dt
            d = pb.delay(now)
            if d is not None and d <= 0:
                self._publish(pb.pop())
                continue
            if now - last_log >= 5.0:  # long replays show progress
                self.get_logger().info(
                    f"played {pb.published}/{len(pb.messages)} messages" + (" (paused)" if pb.paused else "")
                )
                last_log = now
            wait = 0.1 if d is None else d
            if self._clock_pub is not None:
                wait = min(wait, max(0.0, next_clock - now))
            executor.spin_once(timeout_sec=max(0.0, min(wait, 0.1)))
        for pub in self._reliable:  # every reliable sample delivered before we leave
            pub.wait_for_all_acked(wros_duration(10.0))  # type: ignore[attr-defined]
        self.get_logger().info(f"replay finished: {pb.published} messages")

    # ------------------------------------------------------------------ services
    def _reply(self, response, ok: bool, message: str):
        response.success = ok
        response.message = message
        return response

    def _srv_pause(self, _req, response):
        self.playback.pause(time.monotonic())
        return self._reply(response, True, "paused")

    def _srv_resume(self, _req, response):
        self.playback.resume(time.monotonic())
        return self._reply(response, True, "playing")

    def _srv_toggle(self, _req, response):
        now = time.monotonic()
        (self.playback.resume if self.playback.paused else self.playback.pause)(now)
        return self._reply(response, True, "paused" if self.playback.paused else "playing")

    def _srv_next(self, _req, response):
        if not self.playback.paused:
            return self._reply(response, False, "play_next works while paused")
        m = self.playback.step(time.monotonic())
        if m is None:
            return self._reply(response, False, "no message left")
        self._publish(m)
        return self._reply(response, True, f"published {m.topic}")

    def _srv_rate(self, req, response):
        try:
            self.playback.set_rate(req.rate, time.monotonic())
        except ValueError as exc:
            return self._reply(response, False, str(exc))
        return self._reply(response, True, f"rate {req.rate:g}")

    def _srv_seek(self, req, response):
        try:
            self.playback.seek(req.offset, time.monotonic())
        except ValueError as exc:
            return self._reply(response, False, str(exc))
        return self._reply(response, True, f"at {req.offset:g} s")


def wros_duration(seconds: float):
    from rclpy.duration import Duration

    return Duration(nanoseconds=int(seconds * 1e9))


def _player() -> Player:
    """The node; a bag that cannot be read is a configuration error (exit 2)."""
    try:
        return Player()
    except FileNotFoundError as exc:
        raise ConfigError(f"wbrd_player: {exc}") from None


def _run(node: Player, executor) -> int:
    why = node.wait(executor)
    if why is not None:
        print(f"[wbrd_player] {why}: not playing", flush=True)
        return EXIT_WAIT_TIMEOUT
    node.play(executor)
    return 0


def main(args=None):
    raise SystemExit(
        wros.spin_node(
            _player, args=args, run=_run, node_help=wros.NodeHelp("wbrd_player", __doc__, PlayerParams)
        )
    )


if __name__ == "__main__":
    main()
