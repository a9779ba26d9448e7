"""The C decoder (firmware/core/frame.c, via the host tool wbrd_decode) and the Python
FrameDecoder turn the same mutated streams (commands, telemetry, boot frames) into the same
frames and the same CRC-error count."""

import random
import subprocess

from boards import HOST_DECODE, need

from wbrd_bridge.protocol import (
    Boot,
    Command,
    FrameDecoder,
    Telemetry,
    encode_boot,
    encode_command,
    encode_telemetry,
)


def _line(f):
    b = lambda x: str(int(x))  # noqa: E731
    if isinstance(f, Command):
        return " ".join(
            [
                "C",
                b(f.seq),
                *map(b, f.duty),
                *map(b, f.pumps),
                b(f.enable),
                b(f.estop),
                b(f.estop_reset),
                f"{f.reserved:x}",
            ]
        )
    if isinstance(f, Boot):
        return f"B {f.cause} {f.vector} {f.clock}"
    return " ".join(
        [
            "T",
            b(f.seq),
            *map(b, f.duty),
            *map(b, f.pumps),
            *map(b, f.vacuum_kpa),
            *map(b, f.sealed),
            b(f.watchdog),
            b(f.estop),
            b(f.fault),
            b(f.frame_error),
            b(f.errors),
            b(f.rejected),
            b(f.saturated),
        ]
    )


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
    stream = bytearray()
    for _ in range(20000):
        r = rng.random()
        if r < 0.4:
            stream += bytes(
                rng.choice(b"\xa5\x5a\x01\x82\x83\x00") if rng.random() < 0.5 else rng.randrange(256)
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
    assert sum(line.startswith("B") for line in py) > 100
