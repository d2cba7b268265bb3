#!/usr/bin/env python3
"""Reads an MCAP file with the reference reader (pip package `mcap`) and prints, per
topic, the schema name and encodings, the message count and the time range; parses
every message as JSON; decodes the last foxglove.Grid's float32 cells.

    pip install mcap zstandard lz4
    python3 crates/mcap-scene/tools/check_mcap.py target/scene.mcap

Exits non-zero if a message is not valid JSON or a grid's data does not match its size.
Not run by CI.
"""

import base64
import json
import struct
import sys
from collections import OrderedDict

from mcap.reader import make_reader


def main(path):
    topics = OrderedDict()
    last_grid = None
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        if summary is None:
            print("no summary section")
            return 1
        stats = summary.statistics
        print(f"{path}: {stats.message_count} messages, {len(summary.channels)} channels, "
              f"{len(summary.schemas)} schemas, {len(summary.chunk_indexes)} chunks")
        for schema, channel, message in reader.iter_messages():
            msg = json.loads(message.data)
            entry = topics.setdefault(channel.topic, {
                "schema": schema.name if schema else "(none)",
                "schema_encoding": schema.encoding if schema else "",
                "message_encoding": channel.message_encoding,
                "count": 0,
                "first": message.log_time,
                "last": message.log_time,
            })
            entry["count"] += 1
            entry["first"] = min(entry["first"], message.log_time)
            entry["last"] = max(entry["last"], message.log_time)
            stamp = msg.get("timestamp")
            if stamp is not None and stamp["sec"] * 10**9 + stamp["nsec"] != message.log_time:
                print(f"{channel.topic}: timestamp {stamp} != log time {message.log_time}")
                return 1
            if schema and schema.name == "foxglove.Grid":
                last_grid = (channel.topic, msg)
    for topic, e in topics.items():
        print(f"  {topic:12s} {e['schema']:26s} {e['schema_encoding']}/{e['message_encoding']} "
              f"{e['count']:6d} msgs  t = {e['first'] / 1e9:.3f} .. {e['last'] / 1e9:.3f} s")
    if last_grid is not None:
        topic, g = last_grid
        data = base64.b64decode(g["data"])
        cols = g["column_count"]
        rows = len(data) // g["row_stride"]
        if rows * g["row_stride"] != len(data) or g["row_stride"] != cols * g["cell_stride"]:
            print(f"{topic}: grid data of {len(data)} bytes does not fit its strides")
            return 1
        cells = struct.unpack(f"<{cols * rows}f", data)
        print(f"  last grid on {topic}: {cols} x {rows} cells, fields "
              f"{[(x['name'], x['type']) for x in g['fields']]}, "
              f"first cells {[round(v, 4) for v in cells[:4]]}, "
              f"min {min(cells):.4f} max {max(cells):.4f}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
