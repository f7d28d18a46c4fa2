#!/usr/bin/env python3
"""Runs the release CLI on hostile and degenerate inputs and prints docs/BAD_INPUT.md's table.

Usage: scripts/bad_input_table.py [path/to/aeuav-cli] > docs/BAD_INPUT.md

Every input is made here, in a temporary folder, from the real recordings in ../shared/data/real
and the HDF5 files in ../shared/data/derived/hdf5 (cut, patched or padded in memory) or from
nothing (the ROS 1 bag, written record by record); none is kept. Each row: the case, the command,
the exit status, the first line of what the CLI printed on stderr, the wall time and the peak
resident memory (GNU time's `Maximum resident set size`), and whether every input file is
byte-for-byte what it was before the command ran.
"""

import hashlib
import os
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
REAL = Path(os.environ.get("AEUAV_REAL_DATA", ROOT.parent / "shared" / "data" / "real"))
CLI = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "target" / "release" / "aeuav-cli"
TIMEOUT_S = 120


def digest(path):
    p = Path(path)
    if not p.is_file():
        return None
    return hashlib.sha256(p.read_bytes()).hexdigest()


def run(args, inputs):
    before = {p: digest(p) for p in inputs}
    with tempfile.NamedTemporaryFile("r", suffix=".time") as stats:
        command = ["/usr/bin/time", "-v", "-o", stats.name, str(CLI), *map(str, args)]
        start = time.monotonic()
        try:
            done = subprocess.run(command, capture_output=True, timeout=TIMEOUT_S)
            status, stderr = done.returncode, done.stderr.decode("utf-8", "replace")
            stdout = done.stdout.decode("utf-8", "replace")
        except subprocess.TimeoutExpired:
            status, stderr, stdout = "timeout", "", ""
        wall = time.monotonic() - start
        rss_kb = None
        for line in Path(stats.name).read_text().splitlines():
            if "Maximum resident set size" in line:
                rss_kb = int(line.split(":")[1])
            if line.strip().startswith("Command terminated by signal"):
                status = line.strip()
    after = {p: digest(p) for p in inputs}
    lines = [l for l in stderr.splitlines() if l.strip()]
    error = next((l for l in lines if l.startswith("error")), "")
    if status == 0:
        said = [l.strip() for l in (stdout + stderr).splitlines()]
        error = "read: " + "; ".join(l for l in said if l.startswith(("events", "geometry", "sensor")))[:200]
    return status, error, wall, rss_kb, before == after


def ros1_bag(messages=20, per_message=1000, width=640, height=480, message_type=b"dvs_msgs/EventArray"):
    """A ROS 1 bag (format 2.0, indexed, one uncompressed chunk) of `dvs_msgs/EventArray`
    messages (or of that layout under `message_type`) on /dvs/events, written record by record as the ROS wiki's "Bags/Format/2.0" page
    gives them; returns the bytes and the file offset of the chunk record."""

    def fields(items):
        out = b""
        for name, value in items:
            field = name.encode() + b"=" + value
            out += struct.pack("<I", len(field)) + field
        return out

    def record(header, data):
        header = fields(header)
        return struct.pack("<I", len(header)) + header + struct.pack("<I", len(data)) + data

    conn = struct.pack("<I", 0)
    connection = record(
        [("op", b"\x07"), ("conn", conn), ("topic", b"/dvs/events")],
        fields([("topic", b"/dvs/events"), ("type", message_type), ("md5sum", b"5e8beee5a6c107e504c2e78903c224b8"),
                ("message_definition", b"std_msgs/Header header\nuint32 height\nuint32 width\ndvs_msgs/Event[] events\n")]),
    )
    chunk, index, t_us, start = connection, b"", 1_000_000, b""
    for seq in range(messages):
        events = b""
        for i in range(per_message):
            t_us += 7
            events += struct.pack("<HHIIB", (seq * 31 + i) % width, (seq * 17 + i * 3) % height, t_us // 10**6, t_us % 10**6 * 1000, i % 2)
        stamp = struct.pack("<II", t_us // 10**6, t_us % 10**6 * 1000)
        data = struct.pack("<I", seq) + stamp + struct.pack("<I", 6) + b"camera" + struct.pack("<III", height, width, per_message) + events
        index += stamp + struct.pack("<I", len(chunk))
        start = start if seq else stamp
        chunk += record([("op", b"\x02"), ("conn", conn), ("time", stamp)], data)
    end = stamp
    magic = b"#ROSBAG V2.0\n"
    chunk_pos = len(magic) + 4096  # the bag header record, padded to 4096 bytes as rosbag writes it
    body = record([("op", b"\x05"), ("compression", b"none"), ("size", struct.pack("<I", len(chunk)))], chunk)
    body += record([("op", b"\x04"), ("ver", struct.pack("<I", 1)), ("conn", conn), ("count", struct.pack("<I", messages))], index)
    index_pos = chunk_pos + len(body)
    tail = connection + record(
        [("op", b"\x06"), ("ver", struct.pack("<I", 1)), ("chunk_pos", struct.pack("<Q", chunk_pos)), ("start_time", start),
         ("end_time", end), ("count", struct.pack("<I", 1))],
        conn + struct.pack("<I", messages),
    )
    header = fields([("op", b"\x03"), ("index_pos", struct.pack("<Q", index_pos)), ("conn_count", struct.pack("<I", 1)),
                     ("chunk_count", struct.pack("<I", 1))])
    pad = 4096 - 4 - len(header) - 4
    bag_header = struct.pack("<I", len(header)) + header + struct.pack("<I", pad) + b" " * pad
    return magic + bag_header + body + tail, chunk_pos


def main():
    tmp = Path(tempfile.mkdtemp(prefix="aeuav-bad-input-"))
    cases = []

    def case(name, args, inputs):
        cases.append((name, args, inputs))

    pedestrians = (REAL / "expelliarmus/evt3_test_pedestrians.raw").read_bytes()
    header_end = 0
    while pedestrians.startswith(b"% ", header_end):
        header_end = pedestrians.index(b"\n", header_end) + 1
    events = pedestrians[header_end:]

    huge = tmp / "geometry-65535.raw"
    huge.write_bytes(b"% evt 3.0\n% geometry 65535x65535\n% end\n" + events)
    case("RAW header claiming a 65535x65535 sensor", ["track", huge, "--init", "320,240,20,20", "-o", tmp / "t.csv"], [huge])

    big_header = tmp / "header-20MB.raw"
    big_header.write_bytes(b"% evt 3.0\n" + b"".join(b"%% k%d v\n" % i for i in range(2_000_000)) + events)
    case("RAW header of 2,000,000 `% k v` lines (20 MB)", ["info", big_header], [big_header])

    long_line = tmp / "header-line.raw"
    long_line.write_bytes(b"% evt 3.0\n% date " + b"2" * 20_000_000 + b"\n" + events)
    case("RAW header line of 20 MB", ["info", long_line], [long_line])

    no_key = tmp / "no-key.raw"
    no_key.write_bytes(b"% camera something\n" + events)
    case("RAW `% ` header without `evt`/`format` key", ["info", no_key], [no_key])

    case("/dev/zero read as CSV", ["info", "/dev/zero", "--in-format", "csv"], [])

    csv_line = tmp / "long-line.csv"
    csv_line.write_bytes(b"t,x,y,p\n0,1,2,1\n" + b"9" * 50_000_000)
    case("CSV line of 50 MB", ["info", csv_line], [csv_line])

    bom = tmp / "bom.csv"
    bom.write_bytes("\ufefft,x,y,p\r\n1,2,3,1\r\n2,4,5,0\r\n".encode())
    case("CSV with a UTF-8 byte-order mark (read)", ["info", bom], [bom])

    unsorted = tmp / "unsorted.csv"
    unsorted.write_bytes(b"t,x,y,p\n5,1,1,1\n9,2,2,0\n3,1,1,1\n")
    case("CSV with times out of order", ["info", unsorted], [unsorted])

    aedat = bytearray((REAL / "tonic/sample.aedat4").read_bytes())
    (size,) = struct.unpack_from("<i", aedat, 14)
    struct.pack_into("<i", aedat, 18 + size + 4, 255 << 20)
    claims_aedat = tmp / "claims.aedat4"
    claims_aedat.write_bytes(bytes(aedat[: 1 << 20]))
    case("AEDAT4 of 1 MB, a packet claiming 255 MB", ["info", claims_aedat], [claims_aedat])

    claims_mcap = tmp / "claims.mcap"
    claims_mcap.write_bytes((b"\x89MCAP0\r\n" + b"\x05" + struct.pack("<Q", 255 << 20)).ljust(1 << 20, b"\0"))
    case("MCAP of 1 MB, a record claiming 255 MB", ["info", claims_mcap], [claims_mcap])

    mcap = (REAL / "event_camera_py/test_events_1.mcap").read_bytes()
    cut = tmp / "cut-90.mcap"
    cut.write_bytes(mcap[: len(mcap) * 9 // 10])
    case("MCAP cut at 90 % (no summary, no footer)", ["info", cut], [cut])
    case("the same, converted", ["convert", cut, tmp / "cut.raw"], [cut])

    corrupt = bytearray(mcap)
    for i in range(len(corrupt) // 2, len(corrupt) // 2 + 64):
        corrupt[i] ^= 0xA5
    corrupt_mcap = tmp / "corrupt.mcap"
    corrupt_mcap.write_bytes(bytes(corrupt))
    case("MCAP with 64 bytes flipped mid-file", ["info", corrupt_mcap], [corrupt_mcap])

    for ext in ["raw", "dat", "evt2", "mcap", "aedat4", "csv", "npy", "h5", "bag"]:
        empty = tmp / f"empty.{ext}"
        empty.write_bytes(b"")
        case(f"empty .{ext} (0 bytes)", ["info", empty], [empty])

    header_only = tmp / "header-only.raw"
    header_only.write_bytes(b"% evt 3.0\n% geometry 640x480\n% end\n")
    case("RAW header only (0 events: an empty result)", ["info", header_only], [header_only])

    def npy(descr, count, data):
        text = "{'descr': %s, 'fortran_order': False, 'shape': (%d,), }" % (descr, count)
        total = 10 + len(text) + 1
        text += " " * (-total % 64) + "\n"
        return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(text)) + text.encode() + data

    cd = "[('x', '<u2'), ('y', '<u2'), ('p', '<i2'), ('', '|V2'), ('t', '<i8')]"
    short = tmp / "short.npy"
    short.write_bytes(npy(cd, 10**12, bytes(1 << 20)))
    case("NPY claiming 10^12 records, 1 MB of data", ["info", short], [short])

    trailing = tmp / "trailing.npy"
    trailing.write_bytes(npy(cd, 0, bytes(16 * 1000)))
    case("NPY of shape (0,) followed by 1000 records", ["info", trailing], [trailing])

    faery = tmp / "faery.npy"
    record = struct.pack("<QHH?", 5, 3, 4, True) + struct.pack("<QHH?", 9, 7, 8, False)
    faery.write_bytes(npy("[('t', '<u8'), ('x', '<u2'), ('y', '<u2'), (('on', 'p'), '|b1')]", 2, record))
    case("NPY of faery's dtype, `p` titled `on` (read)", ["info", faery], [faery])

    nested = tmp / "nested.npy"
    nested.write_bytes(npy("[" * 30000, 1, b""))
    case("NPY header nesting 30,000 brackets", ["info", nested], [nested])

    hdf5 = REAL.parent / "derived" / "hdf5"
    ecf = (hdf5 / "evk4_ecf.hdf5").read_bytes()
    cut_h5 = tmp / "cut-50.hdf5"
    cut_h5.write_bytes(ecf[: len(ecf) // 2])
    case("HDF5 (ECF) cut at 50 %", ["info", cut_h5], [cut_h5])

    flipped = bytearray(ecf)
    for i in range(len(flipped) * 6 // 10, len(flipped) * 6 // 10 + 64):
        flipped[i] ^= 0xA5
    corrupt_h5 = tmp / "corrupt-ecf.hdf5"
    corrupt_h5.write_bytes(bytes(flipped))
    case("HDF5 with 64 bytes flipped in an ECF chunk (at 60 %)", ["info", corrupt_h5], [corrupt_h5])

    # The filter pipeline message of /CD/events names filter 36559 (ECF, 0x8ECF); version 1
    # object headers carry no checksum, so the id can be patched in place.
    at = ecf.index(b"\xcf\x8e", 0, 8192)
    assert ecf[at + 8 : at + 11] == b"HDF", ecf[at : at + 24]
    unknown = bytearray(ecf)
    unknown[at : at + 2] = struct.pack("<H", 32100)
    unknown_h5 = tmp / "unknown-filter.hdf5"
    unknown_h5.write_bytes(bytes(unknown))
    case("HDF5 whose /CD/events names filter 32100 (not registered)", ["info", unknown_h5], [unknown_h5])

    dsec = hdf5 / "evk4_dsec.h5"
    case(
        "HDF5 layout naming a dataset that is not events (`/ms_to_idx` as x)",
        ["info", dsec, "--hdf5-layout", "x=/ms_to_idx,y=/events/y,t=/events/t,p=/events/p"],
        [dsec],
    )
    case("HDF5 layout naming a compound that is not events (`/CD/indexes`)", ["info", hdf5 / "evk4_ecf.hdf5", "--hdf5-layout", "events=/CD/indexes"], [hdf5 / "evk4_ecf.hdf5"])

    bag, chunk_pos = ros1_bag()
    whole_bag = tmp / "whole.bag"
    whole_bag.write_bytes(bag)
    case("ROS 1 bag written here, 20,000 events (read)", ["info", whole_bag], [whole_bag])
    cut_bag = tmp / "cut-90.bag"
    cut_bag.write_bytes(bag[: len(bag) * 9 // 10])
    case("ROS 1 bag cut at 90 % (index gone)", ["info", cut_bag], [cut_bag])
    (header_len,) = struct.unpack_from("<I", bag, chunk_pos)
    bogus = bytearray(bag)
    struct.pack_into("<I", bogus, chunk_pos + 4 + header_len, 0xFFFF_FF00)
    bogus_bag = tmp / "bogus-length.bag"
    bogus_bag.write_bytes(bytes(bogus))
    case("ROS 1 bag whose chunk record claims 4 GB of data", ["info", bogus_bag], [bogus_bag])
    case("the same, converted", ["convert", bogus_bag, tmp / "bogus.mcap"], [bogus_bag])
    # The first message's event count (after seq, stamp, frame_id "camera", height, width).
    connection_len = 4 + struct.unpack_from("<I", bag, chunk_pos + 4 + header_len + 4)[0]
    connection_len += 4 + struct.unpack_from("<I", bag, chunk_pos + 4 + header_len + 4 + connection_len)[0]
    message_at = chunk_pos + 4 + header_len + 4 + connection_len
    (message_header_len,) = struct.unpack_from("<I", bag, message_at)
    count_at = message_at + 4 + message_header_len + 4 + 4 + 8 + 4 + 6 + 8
    assert struct.unpack_from("<I", bag, count_at)[0] == 1000
    counted = bytearray(bag)
    struct.pack_into("<I", counted, count_at, 1_000_000)
    count_bag = tmp / "bad-count.bag"
    count_bag.write_bytes(bytes(counted))
    case("ROS 1 bag whose first message says 10^6 events, holding 1000", ["info", count_bag], [count_bag])
    images, _ = ros1_bag(message_type=b"sensor_msgs/Image")
    images_bag = tmp / "images.bag"
    images_bag.write_bytes(images)
    case("ROS 1 bag whose only connection is `sensor_msgs/Image`", ["info", images_bag], [images_bag])
    folder = tmp / "ros2-bag"
    folder.mkdir()
    mcap = (REAL / "event_camera_py/test_events_2/test_events_2_0.mcap").read_bytes()
    (folder / "a.mcap").write_bytes(mcap)
    (folder / "b.mcap").write_bytes(mcap[: len(mcap) * 9 // 10])
    (folder / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  relative_file_paths:\n    - a.mcap\n    - b.mcap\n"
    )
    case("ROS 2 bag folder whose second file is cut at 90 %", ["info", folder], [folder / "a.mcap", folder / "b.mcap"])

    evt3 = REAL / "expelliarmus/evt3_sample.raw"
    copy = tmp / "same.raw"
    copy.write_bytes(evt3.read_bytes())
    case("convert a file onto itself", ["convert", copy, copy], [copy])

    case("--config /dev/zero", ["track", copy, "--init", "320,240,20,20", "--config", "/dev/zero", "-o", tmp / "t2.csv"], [copy])

    print("# Bad input: what the CLI does with it\n")
    print(
        "Made by `scripts/bad_input_table.py` with the release CLI (`cargo build --release -p aeuav-cli`),"
        " every input built in a temporary folder from `../shared/data/real`, `../shared/data/derived/hdf5` or from nothing."
        " Status 1 is a refusal with the message shown; 0 is a read. Time is wall time, memory the peak"
        " resident set (GNU `time -v`); `inputs kept` says every input file is byte-for-byte what it was."
        " None may panic (status 101), abort (134), hang or lose a file.\n"
    )
    print("| case | command | status | message (first line) | wall s | peak RSS MB | inputs kept |")
    print("|---|---|---|---|---|---|---|")
    for name, args, inputs in cases:
        status, error, wall, rss_kb, kept = run(args, inputs)
        shared = str(REAL.parent.parent)
        shown = " ".join(str(a).replace(str(tmp), "$TMP").replace(shared, "../shared") for a in args)
        error = error.replace(str(tmp), "$TMP").replace(shared, "../shared").replace("|", "\\|")
        if len(error) > 260:
            error = error[:257] + "..."
        rss = f"{rss_kb / 1024:.0f}" if rss_kb else "?"
        print(f"| {name} | `aeuav-cli {shown}` | {status} | {error} | {wall:.2f} | {rss} | {'yes' if kept else 'NO'} |")


if __name__ == "__main__":
    main()
