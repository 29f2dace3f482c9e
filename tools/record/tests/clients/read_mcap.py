"""The PyPI `mcap` reader over a hint-record file: per-topic counts, metadata
names, the first estimate decoded, and where reading stopped (a killed
recorder's file ends mid-chunk). Prints one JSON object."""
import json
import sys

from mcap.reader import NonSeekingReader, make_reader

path = sys.argv[1]
counts, first_estimate, error = {}, None, None
with open(path, "rb") as f:
    try:
        # File order, not log-time order: sorting reads the whole file first.
        for schema, channel, message in NonSeekingReader(f).iter_messages(log_time_order=False):
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/hint/filter/estimate" and first_estimate is None:
                first_estimate = json.loads(message.data)
    except Exception as e:  # the end of a killed recorder's file
        error = f"{type(e).__name__}: {e}"
metadata = []
if error is None:
    with open(path, "rb") as f:
        metadata = [m.name for m in make_reader(f).iter_metadata()]
print(json.dumps({"counts": counts, "metadata": metadata, "first_estimate": first_estimate, "error": error}))
