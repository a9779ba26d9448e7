"""Protocol v2 codec: byte-exact frames, the golden vector file the C firmware also checks,
and the decoder fuzz property (never raises, returns exactly the frames sent, resyncs)."""

import binascii
import random
import time
from pathlib import Path

import pytest

from wbrd_bridge import golden
from wbrd_bridge.protocol import (
    Command,
    FrameDecoder,
    ProtocolError,
    Telemetry,
    encode_command,
    encode_telemetry,
    make_frame,
    stop_frame,
)

GOLDEN = Path(__file__).resolve().parents[1] / "firmware" / "test" / "golden_frames.txt"


def test_golden_file_is_what_the_codec_writes():
    assert GOLDEN.read_text().splitlines() == golden.vectors(), (
        "firmware/test/golden_frames.txt is stale: python -m wbrd_bridge.golden firmware/test/golden_frames.txt"
    )
    kinds = [line.split()[0] for line in golden.vectors() if not line.startswith("#")]
    assert (kinds.count("K"), kinds.count("C"), kinds.count("T"), kinds.count("B"), kinds.count("X")) == (
        3,
        13,
        6,
        5,
        5,
    )


def test_command_flags_byte():
    assert encode_command([0] * 5, (1, 1), 3, enable=False, estop=True)[11] == 0x02
    assert encode_command([0] * 5, (1, 1), 3, enable=False, estop_reset=True)[11] == 0x04
    assert encode_command([0] * 5, (1, 1), 3, enable=True, estop=True, estop_reset=True)[11] == 0x07
    (c,) = FrameDecoder().feed(make_frame(bytes([1, 5, 0, 0, 0, 0, 0, 0xE1, 0xFD, 0xF9])))
    assert c == Command(5, (0,) * 5, (1, 0), True, False, False, 0xE0FCF8)


def test_telemetry_frame_is_byte_exact():
    t = Telemetry(
        seq=7,
        duty=(100, -255, 0, 3, -1),
        pumps=(1, 0),
        vacuum_kpa=(60, 300),
        sealed=(True, False),
        watchdog=True,
        estop=False,
        fault=True,
        frame_error=True,
        errors=257,
        rejected=3,
    )
    frame = encode_telemetry(t)
    body = bytes([0x82, 7, 100, 255, 0, 3, 1, 0b01001, 0b01, 0b110101, 60, 255, 1, 3])
    assert frame == b"\xa5\x5a" + body + binascii.crc_hqx(body, 0xFFFF).to_bytes(2, "big")
    assert len(frame) == 18
    (back,) = FrameDecoder().feed(frame)
    assert back == Telemetry(
        7, (100, -255, 0, 3, -1), (1, 0), (60, 255), (True, False), True, False, True, True, 1, 3
    )


def test_telemetry_refuses_bad_fields():
    t = Telemetry(0, (0, 0, 0, 0, 300), (1, 1), (0, 0), (False, False), False, False, False, False, 0, 0)
    with pytest.raises(ProtocolError):
        encode_telemetry(t)


def _fuzz(seed: int, n_streams: int):
    """n_streams mutated streams through ONE decoder: each is garbage (rich in sync and type
    bytes), valid frames, bit-flipped and truncated frames, in random order and chunking,
    then a sentinel frame. Returns (frames sent, frames decoded, corrupt pieces)."""
    rng = random.Random(seed)
    pool = [
        encode_command(
            [rng.randint(-255, 255) for _ in range(5)],
            (rng.randint(0, 1), rng.randint(0, 1)),
            rng.randrange(256),
            enable=rng.random() < 0.8,
        )
        for _ in range(200)
    ]
    pool += [
        encode_telemetry(
            Telemetry(
                rng.randrange(256),
                tuple(rng.randint(-255, 255) for _ in range(5)),
                (1, 0),
                (rng.randrange(256), 7),
                (True, False),
                False,
                True,
                False,
                rng.random() < 0.5,
                rng.randrange(256),
                rng.randrange(256),
            )
        )
        for _ in range(56)
    ]
    alphabet = b"\xa5\x5a\x01\x82\x00\xff"
    dec = FrameDecoder()
    sent, got, corrupt = [], [], 0
    for _ in range(n_streams):
        stream = bytearray()
        for _ in range(rng.randint(1, 4)):
            r = rng.random()
            if r < 0.35:
                k = rng.randint(1, 12)
                stream += bytes(
                    rng.choice(alphabet) if rng.random() < 0.5 else rng.randrange(256) for _ in range(k)
                )
            elif r < 0.7:
                f = rng.choice(pool)
                stream += f
                sent.append(f)
            else:
                bad = bytearray(rng.choice(pool))
                for i in rng.sample(range(2, len(bad)), rng.randint(1, 3)):  # distinct bytes: never a no-op
                    bad[i] ^= 1 << rng.randrange(8)
                if rng.random() < 0.3:
                    del bad[rng.randrange(3, len(bad)) :]  # truncated
                stream += bad
                corrupt += 1
        sentinel = rng.choice(pool)
        stream += sentinel
        sent.append(sentinel)
        i = 0
        while i < len(stream):
            k = rng.randint(1, 24)
            got += dec.feed(bytes(stream[i : i + k]))
            i += k
    got += dec.feed(bytes(18))  # flush: a frame can wait behind a longer candidate's header
    return [FrameDecoder().feed(f)[0] for f in sent], got, corrupt


def test_decoder_fuzz_100k_streams():
    t0 = time.monotonic()
    sent, got, corrupt = _fuzz(seed=20240601, n_streams=100_000)
    elapsed = time.monotonic() - t0
    assert len(sent) > 150_000 and corrupt > 40_000
    assert got == sent  # nothing lost, nothing invented, in order: it resynchronised every time
    assert elapsed < 20, f"fuzz took {elapsed:.1f} s"


def test_stop_frame_is_the_rearm_frame():
    (c,) = FrameDecoder().feed(stop_frame(200))
    assert c == Command(200, (0,) * 5, (1, 1), False, False, False, 0)
