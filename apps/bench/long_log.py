#!/usr/bin/env python3
"""Makes a long dataset from copies of a shorter one, for the memory benchmark (memory.sh).

    long_log.py SOURCE OUT COPIES

The simulator holds a whole log in memory, so an hour of log is made from COPIES time-shifted
copies of one log (e.g. 12 x 300 s): copy k is shifted by k times the source's span and, after the
first, starts at its second row (its first row has the previous copy's last time). A 300 s trot in
place at 1.4 Hz is a whole number of gait cycles, so the copies join almost continuously (the
gait phase matches; the base and the feet have wandered by millimetres). Every CSV of the
dataset is copied this way, line by line (memory does not grow with the output); time stamps are
written in shortest round-trip form, the other fields as they are. meta.yaml is copied with a
description of what was done (segments, if any, are dropped). Writes into OUT.partial, then
renames it to OUT.
"""
import os
import shutil
import sys


def span(path):
    """First and last time stamp of a CSV (the first column)."""
    with open(path, "rb") as f:
        f.readline()
        first = float(f.readline().split(b",", 1)[0])
        f.seek(0, os.SEEK_END)
        size = f.tell()
        f.seek(max(0, size - 65536))
        last_line = f.read().rstrip(b"\n").rsplit(b"\n", 1)[-1]
    return first, float(last_line.split(b",", 1)[0])


def copy_csv(src, dst, copies, shift):
    with open(src, "rb") as f_in, open(dst, "wb", buffering=1 << 22) as out:
        header = f_in.readline()
        out.write(header)
        for k in range(copies):
            f_in.seek(len(header))
            if k > 0:
                f_in.readline()  # the previous copy's last time
            offset = k * shift
            for line in f_in:
                t, rest = line.split(b",", 1)
                out.write(repr(float(t) + offset).encode() + b"," + rest if k else line)


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    src, out, copies = sys.argv[1], sys.argv[2], int(sys.argv[3])
    t0, t1 = span(os.path.join(src, "imu.csv"))
    shift = t1 - t0
    tmp = out + ".partial"
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    for name in sorted(os.listdir(src)):
        if name.endswith(".csv"):
            copy_csv(os.path.join(src, name), os.path.join(tmp, name), copies, shift)
    with open(os.path.join(src, "meta.yaml")) as f_in, open(os.path.join(tmp, "meta.yaml"), "w") as f_out:
        skipping = False
        for line in f_in:
            if line.startswith("segments:"):
                skipping = True
                continue
            if skipping and (line.startswith(" ") or line.startswith("-")):
                continue
            skipping = False
            if line.startswith("description:"):
                line = 'description: "%d time-shifted copies of %s (apps/bench/long_log.py)"\n' % (copies, src)
            f_out.write(line)
    shutil.rmtree(out, ignore_errors=True)
    os.rename(tmp, out)


if __name__ == "__main__":
    main()
