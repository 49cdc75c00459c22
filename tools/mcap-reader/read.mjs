// Test-only: reads an MCAP recording with the reference readers, not mnemo's code: @mcap/core
// (the indexed reader, which walks the summary, chunk indexes and message indexes and checks
// every CRC; then the stream reader, record by record) and @foxglove/omgidl-serialization, which
// decodes each message by the IDL text embedded as its channel's schema. Prints one JSON line per
// message: {topic, schema, sequence, log_time, publish_time, data}; octet arrays as base64,
// 64-bit integers as numbers when they are exact, else as strings. Exits 1 with the reason on
// any error.
import { open } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";

function plain(v) {
  if (typeof v === "bigint") return Number.isSafeInteger(Number(v)) ? Number(v) : v.toString();
  if (v instanceof Uint8Array) return Buffer.from(v).toString("base64");
  if (ArrayBuffer.isView(v)) return Array.from(v, plain);
  if (Array.isArray(v)) return v.map(plain);
  if (v && typeof v === "object") {
    const out = {};
    for (const [k, x] of Object.entries(v)) out[k] = plain(x);
    return out;
  }
  return v;
}

async function main() {
  const path = process.argv[2];
  if (!path) throw new Error("usage: node read.mjs FILE.mcap");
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
  for (const [id, channel] of reader.channelsById) {
    const schema = reader.schemasById.get(channel.schemaId);
    if (!schema) throw new Error(`channel ${channel.topic} has no schema`);
    if (schema.encoding !== "omgidl") throw new Error(`schema ${schema.name}: encoding ${schema.encoding}`);
    if (channel.messageEncoding !== "cdr") throw new Error(`channel ${channel.topic}: ${channel.messageEncoding}`);
    const text = new TextDecoder().decode(schema.data);
    decoders.set(id, { topic: channel.topic, schema: schema.name, reader: new MessageReader(schema.name, parseIDL(text)) });
  }
  let indexed = 0;
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    const d = decoders.get(m.channelId);
    const data = d.reader.readMessage(m.data);
    console.log(JSON.stringify({
      topic: d.topic, schema: d.schema, sequence: m.sequence,
      log_time: plain(m.logTime), publish_time: plain(m.publishTime), data: plain(data),
    }));
    ++indexed;
  }
  // The same file record by record: every record well formed, CRCs (chunks, data section) right.
  const stream = new McapStreamReader({ validateCrcs: true });
  stream.append(new Uint8Array(await (await open(path, "r")).readFile()));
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
