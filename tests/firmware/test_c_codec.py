"""The C decoder (firmware/core/frame.c, via the host tool wbrd_decode) and the Python
FrameDecoder turn the same mutated streams (commands, cap frames, info requests, telemetry,
boot and info frames) into the same frames and the same CRC-error count."""

import random
import subprocess

from boards import HOST_DECODE, need

from wbrd_bridge.golden import describe
from wbrd_bridge.protocol import (
    Boot,
    FrameDecoder,
    Info,
    Telemetry,
    encode_boot,
    encode_cap,
    encode_command,
    encode_info,
    encode_telemetry,
    info_request,
)


def _line(f):
    return " ".join(describe(f))


def test_c_and_python_decoders_agree_on_a_mutated_stream():
    need(HOST_DECODE.exists(), f"{HOST_DECODE} not built")
    rng = random.Random(7)
    frames = [
        encode_command(
            [rng.randint(-255, 255) for _ in range(5)], (1, 0), rng.randrange(256), estop=rng.random() < 0.1
        )
        for _ in range(50)
    ]
    frames.append(
        encode_telemetry(
            Telemetry(1, (1, -2, 3, -4, 5), (0, 1), (9, 200), (False, True), True, False, True, False, 4, 5)
        )
    )
    frames.append(
        encode_telemetry(
            Telemetry(2, (0,) * 5, (1, 1), (255, 3), (True, False), False, False, False, True, 1, 0, True)
        )
    )
    frames += [encode_boot(Boot(0x20, 3)), encode_boot(Boot(0x88, 34, 2))]
    frames += [encode_cap(80), encode_cap(255), info_request(), encode_info(Info(3, 200, "v3-1-gabc"))]
    frames.append(
        encode_telemetry(
            Telemetry(3, (80, 0, 0, 0, -80), (1, 1), (4, 5), (False, False), *(False,) * 4, 0, 2, duty_cap=80)
        )
    )
    stream = bytearray()
    for _ in range(20000):
        r = rng.random()
        if r < 0.4:
            stream += bytes(
                rng.choice(b"\xa5\x5a\x01\x02\x03\x84\x83\x85\x00")
                if rng.random() < 0.5
                else rng.randrange(256)
                for _ in range(rng.randint(1, 10))
            )
        else:
            f = bytearray(rng.choice(frames))
            if r < 0.7:
                f[rng.randrange(2, len(f))] ^= 1 << rng.randrange(8)
            stream += f
    dec = FrameDecoder()
    py = [_line(f) for f in dec.feed(bytes(stream))] + [f"E {dec.crc_errors}"]
    c = subprocess.run(
        [str(HOST_DECODE)], input=bytes(stream), capture_output=True, check=True
    ).stdout.decode()
    assert c.splitlines() == py
    assert len(py) > 5000 and dec.crc_errors > 5000
    for kind in "BPQIT":
        assert sum(line.startswith(kind) for line in py) > 50, kind
