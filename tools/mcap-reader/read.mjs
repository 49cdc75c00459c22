// Test-only: reads an MCAP recording with the reference readers, not mnemo's code: @mcap/core
// (the indexed reader, which walks the summary, chunk indexes and message indexes and checks
// every CRC; then the stream reader, record by record) and, by each channel's schema encoding,
// @foxglove/omgidl-serialization (`omgidl`: the IDL text) or @foxglove/rosmsg +
// @foxglove/rosmsg2-serialization (`ros2msg`: a rosbag2 file's .msg text with its dependencies,
// what Foxglove uses for ROS 2 bags; each message, encoded again, must be as long as it was, up
// to the at most 3 bytes RTPS pads a payload with to a multiple of 4, and decode to the same
// values: the schema describes the payload exactly). Prints one JSON
// line per message: {topic, schema, sequence, log_time, publish_time, data}; octet arrays as
// base64, 64-bit integers as numbers when they are exact, else as strings. With --channels it
// first prints {"profile", "channels": [{topic, schema, schema_encoding, message_encoding,
// metadata}]}; with --max-bytes N, byte arrays longer than N print as {"size": length}. Exits 1
// with the reason on any error.
import { open, readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import { parse as parseRosMsg } from "@foxglove/rosmsg";
import { MessageReader as Ros2MessageReader, MessageWriter as Ros2MessageWriter } from "@foxglove/rosmsg2-serialization";

// --max-bytes N: byte arrays longer than N print as {"size": N} (a raw frame is megabytes).
let maxBytes = Infinity;

function plain(v) {
  if (typeof v === "bigint") return Number.isSafeInteger(Number(v)) ? Number(v) : v.toString();
  if (v instanceof Uint8Array) return v.length > maxBytes ? { size: v.length } : Buffer.from(v).toString("base64");
  if (ArrayBuffer.isView(v)) return Array.from(v, plain);
  if (Array.isArray(v)) return v.map(plain);
  if (v && typeof v === "object") {
    const out = {};
    for (const [k, x] of Object.entries(v)) out[k] = plain(x);
    return out;
  }
  return v;
}

// Deep equality of two decoded messages (typed arrays element by element).
function same(a, b) {
  if (a === b) return true;
  if (typeof a !== typeof b || a === null || b === null || typeof a !== "object") {
    return typeof a === "number" && Number.isNaN(a) && Number.isNaN(b);
  }
  if (ArrayBuffer.isView(a) || Array.isArray(a)) {
    if (a.length !== b.length) return false;
    for (let i = 0; i < a.length; ++i) if (!same(a[i], b[i])) return false;
    return true;
  }
  const ka = Object.keys(a), kb = Object.keys(b);
  return ka.length === kb.length && ka.every((k) => same(a[k], b[k]));
}

async function main() {
  const args = process.argv.slice(2);
  const channels = args.includes("--channels");
  const mb = args.indexOf("--max-bytes");
  if (mb >= 0) maxBytes = Number(args.splice(mb, 2)[1]);
  const path = args.find((a) => !a.startsWith("--"));
  if (!path) throw new Error("usage: node read.mjs [--channels] [--max-bytes N] FILE.mcap");
  const handle = await open(path, "r");
  const readable = {
    size: async () => BigInt((await handle.stat()).size),
    read: async (offset, length) => {
      const buf = Buffer.alloc(Number(length));
      const { bytesRead } = await handle.read(buf, 0, Number(length), Number(offset));
      if (bytesRead !== Number(length)) throw new Error(`short read at ${offset}`);
      return new Uint8Array(buf.buffer, buf.byteOffset, bytesRead);
    },
  };
  const reader = await McapIndexedReader.Initialize({ readable });
  const decoders = new Map();
  const listed = [];
  for (const [id, channel] of reader.channelsById) {
    const schema = reader.schemasById.get(channel.schemaId);
    if (!schema) throw new Error(`channel ${channel.topic} has no schema`);
    if (channel.messageEncoding !== "cdr") throw new Error(`channel ${channel.topic}: ${channel.messageEncoding}`);
    const text = new TextDecoder().decode(schema.data);
    let decode;
    if (schema.encoding === "omgidl") {
      const r = new MessageReader(schema.name, parseIDL(text));
      decode = (bytes) => r.readMessage(bytes);
    } else if (schema.encoding === "ros2msg") {
      const defs = parseRosMsg(text, { ros2: true });
      const r = new Ros2MessageReader(defs);
      const w = new Ros2MessageWriter(defs);
      decode = (bytes) => {
        const msg = r.readMessage(bytes);
        // Encoded again it is as long, and reads back the same. Not byte for byte: CDR leaves its
        // alignment padding unspecified (a writer's reused buffer keeps old bytes there). A DDS
        // receiver cannot tell a payload's end padding from data (RTPS submessages are 4-byte
        // aligned), so up to 3 bytes more may follow, to a multiple of 4.
        const again = w.writeMessage(msg);
        const extra = bytes.length - again.length;
        if (extra < 0 || extra > 3 || (extra > 0 && bytes.length % 4 !== 0)) {
          throw new Error(`${channel.topic}: a ${schema.name} of ${bytes.length} bytes encodes again as ${again.length} bytes`);
        }
        if (!same(r.readMessage(again), msg)) {
          throw new Error(`${channel.topic}: a ${schema.name} does not read back as it was`);
        }
        return msg;
      };
    } else {
      throw new Error(`schema ${schema.name}: encoding ${schema.encoding}`);
    }
    decoders.set(id, { topic: channel.topic, schema: schema.name, decode });
    listed.push({ topic: channel.topic, schema: schema.name, schema_encoding: schema.encoding,
                  message_encoding: channel.messageEncoding, metadata: Object.fromEntries(channel.metadata) });
  }
  if (channels) console.log(JSON.stringify({ profile: reader.header.profile, channels: listed }));
  let indexed = 0;
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    const d = decoders.get(m.channelId);
    const data = d.decode(m.data);
    console.log(JSON.stringify({
      topic: d.topic, schema: d.schema, sequence: m.sequence,
      log_time: plain(m.logTime), publish_time: plain(m.publishTime), data: plain(data),
    }));
    ++indexed;
  }
  // The same file record by record: every record well formed, CRCs (chunks, data section) right.
  const stream = new McapStreamReader({ validateCrcs: true });
  stream.append(new Uint8Array(await readFile(path)));
  let streamed = 0, footer = false;
  for (let r; (r = stream.nextRecord()); ) {
    if (r.type === "Message") ++streamed;
    if (r.type === "Footer") footer = true;
  }
  if (!stream.done()) throw new Error("stream reader: file does not end where it should");
  if (!footer) throw new Error("stream reader: no footer");
  if (streamed !== indexed) throw new Error(`indexed reader saw ${indexed} messages, stream reader ${streamed}`);
  if (reader.statistics && Number(reader.statistics.messageCount) !== indexed) {
    throw new Error(`statistics say ${reader.statistics.messageCount} messages, ${indexed} read`);
  }
  await handle.close();
}

main().catch((e) => {
  console.error(`read.mjs: ${e.message}`);
  process.exit(1);
});
