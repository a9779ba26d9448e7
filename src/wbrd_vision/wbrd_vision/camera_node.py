"""wbrd_camera: minimal node (declares its parameters, publishes /diagnostics).

Replaced by the real node in its package's issue.
"""
from wbrd_common.minimal_node import main_for


def main(args=None):
    raise SystemExit(main_for("wbrd_camera", args=args))


if __name__ == "__main__":
    main()
