#!/usr/bin/python3
"""Writes a ROS 2 recording (rosbag2) with the messages of a ROS 1 bag, for the tests of `p4d import rosbag` on
ROS 2 recordings (tests/rosbag2_test.sh): the same frames as tests/make_bag.py writes for ROS 1, CDR-serialised.

Storage: a rosbag2 folder (metadata.yaml and its splits) of MCAP files (chunks uncompressed, zstd or lz4; with or
without summary) or sqlite3 .db3 files (with or without the schema table of newer distributions); per-message
(compression_mode MESSAGE) or per-file (FILE) zstd; little- or big-endian CDR; type names with or without "/msg/";
realsense-ros 4.x topic names (/NS/NS/color/...). Damaged recordings for the bad-input cases (--damage). Written
against the MCAP specification (https://mcap.dev/spec) and the rosbag2 sqlite3 schema; needs Debian's
python3-rosbag, python3-zstandard and python3-lz4.
"""
import argparse
import base64
import json
import os
import sqlite3
import struct
import sys
import zlib

import lz4.frame
import rosbag
import yaml
import zstandard

MAGIC = b"\x89MCAP0\r\n"
HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX, CHUNK_INDEX, STATISTICS, DATA_END = (
    0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x0B, 0x0F)
SEPARATOR = "=" * 80 + "\n"
HEADER_DEF = SEPARATOR + "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n" + SEPARATOR + \
    "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
DEFINITIONS = {
    "sensor_msgs/Image": "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\n"
                         "uint32 step\nuint8[] data\n" + HEADER_DEF,
    "sensor_msgs/CompressedImage": "std_msgs/Header header\nstring format\nuint8[] data\n" + HEADER_DEF,
    "sensor_msgs/CameraInfo": "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n"
                              "float64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\n"
                              "uint32 binning_y\nRegionOfInterest roi\n" + HEADER_DEF + SEPARATOR +
                              "MSG: sensor_msgs/RegionOfInterest\nuint32 x_offset\nuint32 y_offset\nuint32 height\n"
                              "uint32 width\nbool do_rectify\n",
    "sensor_msgs/JointState": "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
                              "float64[] effort\n" + HEADER_DEF,
    "tf2_msgs/TFMessage": "geometry_msgs/TransformStamped[] transforms\n" + SEPARATOR +
                          "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\n"
                          "Transform transform\n" + SEPARATOR + "MSG: geometry_msgs/Transform\nVector3 translation\n"
                          "Quaternion rotation\n" + SEPARATOR + "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\n"
                          "float64 z\n" + SEPARATOR + "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\n"
                          "float64 z 0\nfloat64 w 1\n" + HEADER_DEF,
}


class Cdr:
    """XCDR1: a 4-byte encapsulation header, primitives aligned to their size counted after it."""

    def __init__(self, big_endian):
        self.order = ">" if big_endian else "<"
        self.buf = bytearray(b"\x00\x00\x00\x00" if big_endian else b"\x00\x01\x00\x00")

    def put(self, fmt, value):
        size = struct.calcsize(fmt)
        while (len(self.buf) - 4) % size:
            self.buf.append(0)
        self.buf += struct.pack(self.order + fmt, value)

    def string(self, text):
        data = text.encode()
        self.put("I", len(data) + 1)
        self.buf += data + b"\x00"

    def octets(self, data):
        self.put("I", len(data))
        self.buf += bytes(data)

    def doubles(self, values, counted=True):
        if counted:
            self.put("I", len(values))
        for v in values:
            self.put("d", v)

    def header(self, h):
        self.put("i", h.stamp.secs)
        self.put("I", h.stamp.nsecs)
        self.string(h.frame_id)


def serialise(datatype, m, big_endian):
    """The CDR of a ROS 1 message (genpy) as its ROS 2 counterpart."""
    w = Cdr(big_endian)
    if datatype == "sensor_msgs/Image":
        w.header(m.header)
        w.put("I", m.height), w.put("I", m.width), w.string(m.encoding), w.put("B", m.is_bigendian)
        w.put("I", m.step), w.octets(m.data)
    elif datatype == "sensor_msgs/CompressedImage":
        w.header(m.header), w.string(m.format), w.octets(m.data)
    elif datatype == "sensor_msgs/CameraInfo":
        w.header(m.header)
        w.put("I", m.height), w.put("I", m.width), w.string(m.distortion_model)
        w.doubles(m.D), w.doubles(m.K, False), w.doubles(m.R, False), w.doubles(m.P, False)
        w.put("I", m.binning_x), w.put("I", m.binning_y)
        for v in (m.roi.x_offset, m.roi.y_offset, m.roi.height, m.roi.width):
            w.put("I", v)
        w.put("B", int(m.roi.do_rectify))
    elif datatype == "sensor_msgs/JointState":
        w.header(m.header)
        w.put("I", len(m.name))
        for name in m.name:
            w.string(name)
        w.doubles(m.position), w.doubles(m.velocity), w.doubles(m.effort)
    elif datatype == "tf2_msgs/TFMessage":
        w.put("I", len(m.transforms))
        for t in m.transforms:
            w.header(t.header), w.string(t.child_frame_id)
            tr, q = t.transform.translation, t.transform.rotation
            w.doubles([tr.x, tr.y, tr.z, q.x, q.y, q.z, q.w], False)
    else:
        raise SystemExit("make_bag2: no ROS 2 serialisation for " + datatype)
    return bytes(w.buf)


def ros2_fields(datatype, m):
    """A ROS 1 message as the ROS 2 message's fields (JSON; bytes as {"$bytes": base64}) for tests/mcap_check."""
    def header(h):
        return {"stamp": {"sec": h.stamp.secs, "nanosec": h.stamp.nsecs}, "frame_id": h.frame_id}
    def octets(data):
        return {"$bytes": base64.b64encode(bytes(data)).decode()}
    if datatype == "sensor_msgs/Image":
        return {"header": header(m.header), "height": m.height, "width": m.width, "encoding": m.encoding,
                "is_bigendian": m.is_bigendian, "step": m.step, "data": octets(m.data)}
    if datatype == "sensor_msgs/CompressedImage":
        return {"header": header(m.header), "format": m.format, "data": octets(m.data)}
    if datatype == "sensor_msgs/CameraInfo":
        roi = m.roi
        return {"header": header(m.header), "height": m.height, "width": m.width,
                "distortion_model": m.distortion_model, "d": list(m.D), "k": list(m.K), "r": list(m.R),
                "p": list(m.P), "binning_x": m.binning_x, "binning_y": m.binning_y,
                "roi": {"x_offset": roi.x_offset, "y_offset": roi.y_offset, "height": roi.height,
                        "width": roi.width, "do_rectify": bool(roi.do_rectify)}}
    if datatype == "sensor_msgs/JointState":
        return {"header": header(m.header), "name": list(m.name), "position": list(m.position),
                "velocity": list(m.velocity), "effort": list(m.effort)}
    if datatype == "tf2_msgs/TFMessage":
        return {"transforms": [{"header": header(t.header), "child_frame_id": t.child_frame_id, "transform": {
            "translation": {"x": t.transform.translation.x, "y": t.transform.translation.y,
                            "z": t.transform.translation.z},
            "rotation": {"x": t.transform.rotation.x, "y": t.transform.rotation.y, "z": t.transform.rotation.z,
                         "w": t.transform.rotation.w}}} for t in m.transforms]}
    raise SystemExit("make_bag2: no ROS 2 fields for " + datatype)


def digest(topic, type_name, time_ns, datatype, m):
    """What tests/mcap_check/check.cjs read prints of a message, from the ROS 1 message."""
    out = {"topic": topic, "type": type_name, "time": str(time_ns)}
    stamp = "%d.%09d" % (m.header.stamp.secs, m.header.stamp.nsecs) if hasattr(m, "header") else None
    if datatype == "sensor_msgs/Image":
        out.update(stamp=stamp, frame=m.header.frame_id, width=m.width, height=m.height, encoding=m.encoding,
                   step=m.step, data_crc=zlib.crc32(bytes(m.data)))
    elif datatype == "sensor_msgs/CompressedImage":
        out.update(stamp=stamp, frame=m.header.frame_id, format=m.format, data_crc=zlib.crc32(bytes(m.data)))
    elif datatype == "sensor_msgs/CameraInfo":
        out.update(stamp=stamp, frame=m.header.frame_id, width=m.width, height=m.height, model=m.distortion_model,
                   d=list(m.D), k=list(m.K))
    elif datatype == "tf2_msgs/TFMessage":
        out.update(transforms=[[t.header.frame_id, t.child_frame_id, t.transform.translation.x,
                                t.transform.translation.y, t.transform.translation.z, t.transform.rotation.x,
                                t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w]
                               for t in m.transforms])
    elif datatype == "sensor_msgs/JointState":
        out.update(stamp=stamp, name=list(m.name), position=list(m.position))
    return out


def record(opcode, content):
    return struct.pack("<BQ", opcode, len(content)) + content


def mstr(text):
    data = text.encode() if isinstance(text, str) else text
    return struct.pack("<I", len(data)) + data


class McapFile:
    """An MCAP file as rosbag2's storage plugin writes it: schemas and channels, messages in chunks of about
    `chunk_bytes`, message indexes after each chunk, a summary (schemas, channels, statistics, chunk indexes)."""

    def __init__(self, compression, chunk_bytes, summary, damage):
        self.compression, self.chunk_bytes, self.summary, self.damage = compression, chunk_bytes, summary, damage
        self.out = bytearray(MAGIC + record(HEADER, mstr("ros2") + mstr("p4d make_bag2.py")))
        self.defs, self.chunk, self.index, self.chunk_indexes = bytearray(), bytearray(), {}, bytearray()
        self.times, self.counts, self.channels, self.chunks = [], {}, {}, 0

    def channel(self, topic, type_name, definition_type):
        if topic in self.channels:
            return self.channels[topic]
        cid = len(self.channels) + 1
        schema_id = 99 if self.damage == "schema" and definition_type == "sensor_msgs/Image" else cid
        schema = record(SCHEMA, struct.pack("<H", cid) + mstr(type_name) + mstr("ros2msg") +
                        mstr(DEFINITIONS[definition_type]))
        channel = record(CHANNEL, struct.pack("<HH", cid, schema_id) + mstr(topic) + mstr("cdr") + struct.pack("<I", 0))
        self.out += schema + channel
        self.defs += schema + channel
        self.channels[topic] = cid
        return cid

    def message(self, cid, time_ns, data):
        self.index.setdefault(cid, []).append((time_ns, len(self.chunk)))
        self.chunk += record(MESSAGE, struct.pack("<HIQQ", cid, self.counts.get(cid, 0), time_ns, time_ns) + data)
        self.counts[cid] = self.counts.get(cid, 0) + 1
        self.times.append(time_ns)
        if len(self.chunk) >= self.chunk_bytes:
            self.flush()

    def flush(self):
        if not self.chunk:
            return
        records = bytes(self.chunk)
        crc = zlib.crc32(records)
        times = [t for entries in self.index.values() for t, _ in entries]
        damaged = self.damage in ("crc", "truncate-chunk") and self.chunks == 1  # the second chunk: a frame's
        if damaged and self.damage == "crc":
            records = records[:len(records) // 2] + bytes([records[len(records) // 2] ^ 1]) + records[len(records) // 2 + 1:]
        data = {"": lambda r: r, "zstd": lambda r: zstandard.ZstdCompressor(level=1).compress(r),
                "lz4": lambda r: lz4.frame.compress(r)}[self.compression](records)
        if damaged and self.damage == "truncate-chunk":
            data = data[:len(data) // 2]
        start = len(self.out)
        self.out += record(CHUNK, struct.pack("<QQQI", min(times), max(times), len(self.chunk), crc) +
                           mstr(self.compression) + struct.pack("<Q", len(data)) + data)
        index_start, offsets = len(self.out), bytearray()
        for cid, entries in sorted(self.index.items()):
            offsets += struct.pack("<HQ", cid, len(self.out))
            self.out += record(MESSAGE_INDEX, struct.pack("<HI", cid, 16 * len(entries)) +
                               b"".join(struct.pack("<QQ", t, o) for t, o in entries))
        self.chunk_indexes += record(CHUNK_INDEX, struct.pack("<QQQQ", min(times), max(times), start, index_start - start) +
                                     struct.pack("<I", len(offsets)) + offsets +
                                     struct.pack("<Q", len(self.out) - index_start) + mstr(self.compression) +
                                     struct.pack("<QQ", len(data), len(self.chunk)))
        self.chunk, self.index, self.chunks = bytearray(), {}, self.chunks + 1

    def close(self):
        self.flush()
        self.out += record(DATA_END, struct.pack("<I", 0))
        summary_start = 0
        if self.summary:
            summary_start = len(self.out)
            self.out += self.defs
            counts = b"".join(struct.pack("<HQ", c, n) for c, n in sorted(self.counts.items()))
            self.out += record(STATISTICS, struct.pack("<QHIIIIQQ", len(self.times), len(self.channels),
                                                       len(self.channels), 0, 0, self.chunks,
                                                       min(self.times, default=0), max(self.times, default=0)) +
                               struct.pack("<I", len(counts)) + counts)
            self.out += self.chunk_indexes
        footer = struct.pack("<BQQQ", FOOTER, 20, summary_start, 0)
        crc = zlib.crc32(bytes(self.out[summary_start:]) + footer) if self.summary else 0
        self.out += footer + struct.pack("<I", crc) + MAGIC
        return bytes(self.out)


def write_db3(path, messages, schema_table, damage):
    if os.path.exists(path):
        os.remove(path)
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, "
               "serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL"
               + (", type_description_hash TEXT NOT NULL" if schema_table else "") + ")")
    db.execute("CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, "
               "data BLOB NOT NULL)")
    db.execute("CREATE INDEX timestamp_idx ON messages (timestamp ASC)")
    if schema_table:
        db.execute("CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL)")
        db.execute("INSERT INTO schema VALUES(4, 'jazzy')")
        db.execute("CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, "
                   "metadata TEXT NOT NULL)")
    ids = {}
    for topic, type_name, _, _, _ in messages:
        if topic not in ids:
            ids[topic] = len(ids) + 1
            db.execute("INSERT INTO topics VALUES(?, ?, ?, 'cdr', ''" + (", ''" if schema_table else "") + ")",
                       (ids[topic], topic, type_name))
    db.executemany("INSERT INTO messages(topic_id, timestamp, data) VALUES(?, ?, ?)",
                   [(ids[topic], t, data) for topic, _, _, t, data in messages])
    if damage == "no-topics-table":
        db.execute("DROP TABLE topics")
    db.commit()
    db.close()


def main():
    p = argparse.ArgumentParser()
    p.add_argument("bag", help="the ROS 1 bag whose messages are written (tests/make_bag.py)")
    p.add_argument("out", help="the rosbag2 folder written (or, with --single, the .mcap / .db3 file)")
    p.add_argument("--storage", choices=["mcap", "sqlite3"], default="mcap")
    p.add_argument("--compression", choices=["", "zstd", "lz4"], default="", help="MCAP chunk compression")
    p.add_argument("--chunk-bytes", type=int, default=768 * 1024, help="MCAP chunk size (rosbag2's default)")
    p.add_argument("--no-summary", action="store_true", help="MCAP without summary (a recording cut short)")
    p.add_argument("--mode", choices=["", "MESSAGE", "FILE"], default="", help="rosbag2 zstd compression mode")
    p.add_argument("--splits", type=int, default=1, help="files of the recording")
    p.add_argument("--big-endian", action="store_true")
    p.add_argument("--short-types", action="store_true", help="type names without /msg/ (sensor_msgs/Image)")
    p.add_argument("--realsense4", action="store_true", help="realsense-ros 4.x topics: /NS/color -> /NS/NS/color")
    p.add_argument("--no-schema-table", action="store_true", help=".db3 of Foxy / Galactic (no schema table)")
    p.add_argument("--single", action="store_true", help="one file, no metadata.yaml")
    p.add_argument("--damage", choices=["crc", "truncate-chunk", "schema", "no-topics-table"])
    p.add_argument("--json", action="store_true",
                   help="write OUT as JSON lines of the messages' ROS 2 fields (tests/mcap_check/check.cjs write)")
    p.add_argument("--digest", action="store_true",
                   help="write OUT as JSON lines of what check.cjs read prints of each message")
    args = p.parse_args()

    messages = []  # (topic, type written, ROS 1 type, time ns, cdr)
    json_lines = []
    for topic, m, t in rosbag.Bag(args.bag).read_messages():
        datatype = m._type
        if args.realsense4 and topic.count("/") >= 2 and not topic.startswith(("/tf", "/joint_states")):
            ns = topic.split("/")[1]
            topic = "/" + ns + topic
        package, name = datatype.split("/")
        type_name = datatype if args.short_types else package + "/msg/" + name
        data = serialise(datatype, m, args.big_endian)
        if args.mode == "MESSAGE":
            data = zstandard.ZstdCompressor(level=1).compress(data)
        messages.append((topic, type_name, datatype, t.to_nsec(), data))
        if args.json or args.digest:
            line = digest(topic, type_name, t.to_nsec(), datatype, m) if args.digest else {
                "topic": topic, "type": type_name, "time": str(t.to_nsec()), "definition": DEFINITIONS[datatype],
                "message": ros2_fields(datatype, m)}
            json_lines.append(json.dumps(line))
    if args.json or args.digest:
        with open(args.out, "w") as f:
            f.write("\n".join(json_lines) + "\n")
        return 0
    stem = os.path.basename(os.path.normpath(args.out))
    folder = os.path.dirname(args.out) if args.single else args.out
    os.makedirs(folder or ".", exist_ok=True)
    extension = ".mcap" if args.storage == "mcap" else ".db3"
    per = -(-len(messages) // args.splits)
    names = []
    for k in range(args.splits):
        part = messages[k * per:(k + 1) * per]
        name = os.path.basename(args.out) if args.single else "%s_%d%s" % (stem, k, extension)
        path = os.path.join(folder, name)
        if args.storage == "mcap":
            mcap = McapFile(args.compression, args.chunk_bytes, not args.no_summary, args.damage)
            for topic, type_name, datatype, t, data in part:
                mcap.message(mcap.channel(topic, type_name, datatype), t, data)
            open(path, "wb").write(mcap.close())
        else:
            write_db3(path, part, not args.no_schema_table, args.damage)
        if args.mode == "FILE":
            open(path + ".zstd", "wb").write(zstandard.ZstdCompressor(level=1).compress(open(path, "rb").read()))
            os.remove(path)
            name += ".zstd"
        names.append(name)
    if args.single:
        return 0
    topics = {}
    for topic, type_name, _, _, _ in messages:
        topics.setdefault(topic, [type_name, 0])[1] += 1
    times = [t for _, _, _, t, _ in messages]
    info = {"rosbag2_bagfile_information": {
        "version": 5, "storage_identifier": args.storage, "relative_file_paths": names,
        "duration": {"nanoseconds": max(times) - min(times)}, "starting_time": {"nanoseconds_since_epoch": min(times)},
        "message_count": len(messages),
        "topics_with_message_count": [{"topic_metadata": {"name": n, "type": t, "serialization_format": "cdr",
                                                          "offered_qos_profiles": ""}, "message_count": c}
                                      for n, (t, c) in topics.items()],
        "compression_format": "zstd" if args.mode else "", "compression_mode": args.mode,
        "files": [{"path": n} for n in names]}}
    with open(os.path.join(folder, "metadata.yaml"), "w") as f:
        yaml.safe_dump(info, f, sort_keys=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
