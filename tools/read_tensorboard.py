#!/usr/bin/env python3
"""Prints each scalar tag's count and last (step, value) in run directories, as TensorBoard's own
reader (pip `tensorboard`'s EventAccumulator) sees them: a cross-check of the events files that
`dgn train` writes (dgn-core/src/tensorboard.rs), including its purge of a killed run's orphaned
events at a resume's SessionLog.START.

    python3 tools/read_tensorboard.py runs/lift/dgn/seed1 [more run dirs ...]
"""

import sys

from tensorboard.backend.event_processing.event_accumulator import EventAccumulator


def main(dirs):
    if not dirs:
        sys.exit(__doc__)
    for d in dirs:
        # size_guidance 0 keeps every scalar (the default samples down to 10,000 per tag).
        acc = EventAccumulator(d, size_guidance={"scalars": 0})
        acc.Reload()
        print(d)
        for tag in sorted(acc.Tags()["scalars"]):
            events = acc.Scalars(tag)
            last = events[-1]
            print(f"  {tag:28} {len(events):6}  last step {last.step:8}  value {last.value:.6g}")


if __name__ == "__main__":
    main(sys.argv[1:])
