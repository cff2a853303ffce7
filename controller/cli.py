"""Command-line entry point ``saddlewalk`` (placeholder until the walking loop lands)."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    print("saddlewalk: walking loop not yet available", file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
