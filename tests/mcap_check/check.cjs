// The independent MCAP / ROS 2 CDR side of tests/rosbag2_test.sh: Foxglove's @mcap/core and
// @foxglove/rosmsg2-serialization (pinned in package.json / package-lock.json), not P4D's readers or writers.
//   node check.cjs write MESSAGES.json OUT.mcap [zstd]  writes the messages (JSON lines of make_bag2.py --json) as a
//                                                        ros2 MCAP file, chunks uncompressed or zstd
//   node check.cjs read FILE.mcap                        prints, per message, topic, log time and a digest of the
//                                                        decoded fields (CRCs checked), one JSON line each
// Usage: NODE_PATH=.../node_modules node check.cjs ...
"use strict";
const fs = require("fs");
const zlib = require("zlib");
const { McapWriter, McapIndexedReader } = require("@mcap/core");
const { parse } = require("@foxglove/rosmsg");
const { MessageWriter, MessageReader } = require("@foxglove/rosmsg2-serialization");
const zstd = require("@foxglove/wasm-zstd");
const lz4 = require("@foxglove/wasm-lz4");

class FileWritable {
  constructor(path) {
    this.fd = fs.openSync(path, "w");
    this.offset = 0n;
  }
  async write(buffer) {
    fs.writeSync(this.fd, buffer);
    this.offset += BigInt(buffer.byteLength);
  }
  position() {
    return this.offset;
  }
}

class FileReadable {
  constructor(path) {
    this.fd = fs.openSync(path, "r");
    this.bytes = BigInt(fs.fstatSync(this.fd).size);
  }
  async size() {
    return this.bytes;
  }
  async read(offset, size) {
    const buffer = new Uint8Array(Number(size));
    fs.readSync(this.fd, buffer, 0, Number(size), Number(offset));
    return buffer;
  }
}

// base64 fields ({"$bytes": "..."}) back to Uint8Array.
function revive(value) {
  if (Array.isArray(value)) return value.map(revive);
  if (value && typeof value === "object") {
    if (typeof value.$bytes === "string") return new Uint8Array(Buffer.from(value.$bytes, "base64"));
    const out = {};
    for (const [k, v] of Object.entries(value)) out[k] = revive(v);
    return out;
  }
  return value;
}

async function write(messagesPath, outPath, compression) {
  await zstd.isLoaded;
  const writer = new McapWriter({
    writable: new FileWritable(outPath),
    useChunks: true,
    chunkSize: 768 * 1024,
    compressChunk:
      compression === "zstd"
        ? (data) => ({ compression: "zstd", compressedData: zstd.compress(data, 3) })
        : undefined,
  });
  await writer.start({ profile: "ros2", library: "p4d tests/mcap_check" });
  const channels = new Map();
  const lines = fs.readFileSync(messagesPath, "utf8").split("\n").filter((l) => l.length > 0);
  for (const line of lines) {
    const m = JSON.parse(line);
    if (!channels.has(m.topic)) {
      const schemaId = await writer.registerSchema({
        name: m.type,
        encoding: "ros2msg",
        data: new TextEncoder().encode(m.definition),
      });
      const channelId = await writer.registerChannel({
        topic: m.topic,
        schemaId,
        messageEncoding: "cdr",
        metadata: new Map(),
      });
      channels.set(m.topic, { id: channelId, writer: new MessageWriter(parse(m.definition, { ros2: true })) });
    }
    const channel = channels.get(m.topic);
    const time = BigInt(m.time);
    await writer.addMessage({
      channelId: channel.id,
      sequence: 0,
      logTime: time,
      publishTime: time,
      data: channel.writer.writeMessage(revive(m.message)),
    });
  }
  await writer.end();
}

// A digest of a decoded message: header stamp and frame, sizes, encoding, CRC-32 of image bytes, numbers.
function digest(type, m) {
  const stamp = m.header ? `${m.header.stamp.sec}.${String(m.header.stamp.nanosec).padStart(9, "0")}` : undefined;
  if (type.endsWith("Image") && !type.endsWith("CompressedImage")) {
    return { stamp, frame: m.header.frame_id, width: m.width, height: m.height, encoding: m.encoding,
             step: m.step, data_crc: zlib.crc32(Buffer.from(m.data)) };
  }
  if (type.endsWith("CompressedImage")) {
    return { stamp, frame: m.header.frame_id, format: m.format, data_crc: zlib.crc32(Buffer.from(m.data)) };
  }
  if (type.endsWith("CameraInfo")) {
    return { stamp, frame: m.header.frame_id, width: m.width, height: m.height, model: m.distortion_model,
             d: Array.from(m.d), k: Array.from(m.k) };
  }
  if (type.endsWith("TFMessage")) {
    return { transforms: m.transforms.map((t) => [t.header.frame_id, t.child_frame_id, t.transform.translation.x,
                                                  t.transform.translation.y, t.transform.translation.z,
                                                  t.transform.rotation.x, t.transform.rotation.y,
                                                  t.transform.rotation.z, t.transform.rotation.w]) };
  }
  if (type.endsWith("JointState")) return { stamp, name: m.name, position: Array.from(m.position) };
  return {};
}

async function read(path) {
  await Promise.all([zstd.isLoaded, lz4.isLoaded]);
  const reader = await McapIndexedReader.Initialize({
    readable: new FileReadable(path),
    decompressHandlers: {
      zstd: (data, size) => zstd.decompress(data, Number(size)),
      lz4: (data, size) => lz4(data, Number(size)),
    },
  });
  const readers = new Map();
  for (const [id, channel] of reader.channelsById) {
    const schema = reader.schemasById.get(channel.schemaId);
    const text = new TextDecoder().decode(schema.data);
    readers.set(id, { topic: channel.topic, type: schema.name, reader: new MessageReader(parse(text, { ros2: true })) });
  }
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    const c = readers.get(message.channelId);
    const decoded = c.reader.readMessage(message.data);
    process.stdout.write(JSON.stringify({ topic: c.topic, type: c.type, time: message.logTime.toString(),
                                          ...digest(c.type, decoded) }) + "\n");
  }
}

const [command, ...rest] = process.argv.slice(2);
(command === "write" ? write(rest[0], rest[1], rest[2]) : command === "read" ? read(rest[0]) : Promise.reject(
  new Error("usage: check.cjs write MESSAGES.json OUT.mcap [zstd] | read FILE.mcap"))).catch((e) => {
  process.stderr.write(`check.cjs: ${e.stack || e}\n`);
  process.exit(1);
});
