#!/usr/bin/env python3
"""List the channels of an MCAP recording with their schemas and message counts.

An independent check of what `arnie play --record FILE.mcap` writes, with the `mcap` package
from PyPI (not a test dependency of the Rust workspace):

    python3 -m pip install mcap
    python3 scripts/mcap_summary.py session.mcap

It reads every message (not the summary section), so it also counts a file cut short by a
killed session up to its last whole chunk, and says so. Prints one line per channel: topic,
schema name and encoding, message count, first and last log time (s from the first message).
"""

import sys
from collections import OrderedDict

from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader


def main(path):
    counts = OrderedDict()
    first = None
    truncated = False
    with open(path, "rb") as f:
        # Streams the records front to back, without the summary a killed session never wrote.
        reader = NonSeekingReader(f)
        try:
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                first = message.log_time if first is None else min(first, message.log_time)
                c = counts.setdefault(
                    channel.topic,
                    {
                        "schema": schema.name if schema else "",
                        "encoding": schema.encoding if schema else channel.message_encoding,
                        "count": 0,
                        "t0": message.log_time,
                        "t1": message.log_time,
                    },
                )
                c["count"] += 1
                c["t0"] = min(c["t0"], message.log_time)
                c["t1"] = max(c["t1"], message.log_time)
        except (McapError, EOFError, ValueError) as e:
            truncated = True
            print(f"(file ends early: {e}; counts are up to the last whole chunk)")
    width = max((len(t) for t in counts), default=5)
    print(f"{'topic':<{width}}  {'schema':<26} {'encoding':<10} {'count':>6}  first_s  last_s")
    for topic, c in counts.items():
        t0 = (c["t0"] - first) / 1e9
        t1 = (c["t1"] - first) / 1e9
        print(
            f"{topic:<{width}}  {c['schema']:<26} {c['encoding']:<10} {c['count']:>6}"
            f"  {t0:7.3f}  {t1:7.3f}"
        )
    print(f"{sum(c['count'] for c in counts.values())} messages on {len(counts)} channels")
    return 1 if truncated else 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: mcap_summary.py FILE.mcap")
    sys.exit(main(sys.argv[1]))
