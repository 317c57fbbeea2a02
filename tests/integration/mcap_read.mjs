// Reads an MCAP file with @mcap/core (Foxglove's reader, not written here) and prints what it
// found as JSON: the schemas, the channels with their message counts from the summary
// (McapIndexedReader: Footer, summary section, ChunkIndexes, MessageIndexes) and from reading
// every record in order (McapStreamReader, which checks each chunk's CRC-32).
// usage: node mcap_read.mjs NODE_DIR FILE [--truncate BYTES]
//   NODE_DIR: where `npm install @mcap/core` put node_modules (build/node)
//   --truncate: stream-read only the first BYTES of FILE (the indexed read is skipped)
import { createRequire } from "node:module";
import { readFileSync } from "node:fs";
import path from "node:path";

const [nodeDir, file, flag, bytesArg] = process.argv.slice(2);
const require = createRequire(path.join(path.resolve(nodeDir), "package.json"));
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");

let data = readFileSync(file);
const truncate = flag === "--truncate" ? Number(bytesArg) : undefined;
if (truncate !== undefined) data = data.subarray(0, truncate);

function streamRead(bytes) {
  const reader = new McapStreamReader({ validateCrcs: true });
  reader.append(bytes);
  const counts = {};
  const topics = {};
  let footer = false;
  for (let rec; (rec = reader.nextRecord()) !== undefined; ) {
    if (rec.type === "Channel") topics[rec.id] = rec.topic;
    if (rec.type === "Message") counts[topics[rec.channelId]] = (counts[topics[rec.channelId]] ?? 0) + 1;
    if (rec.type === "Footer") footer = true;
  }
  return { counts, footer, done: reader.done() };
}

async function indexedRead(bytes) {
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
  };
  const reader = await McapIndexedReader.Initialize({ readable });
  const schemas = [...reader.schemasById.values()].map((s) => ({ id: s.id, name: s.name, encoding: s.encoding }));
  const channels = [...reader.channelsById.values()].map((c) => ({
    id: c.id,
    topic: c.topic,
    schema: reader.schemasById.get(c.schemaId)?.name ?? "",
    message_encoding: c.messageEncoding,
    metadata: Object.fromEntries(c.metadata),
  }));
  const summaryCounts = {};
  for (const [id, n] of reader.statistics?.channelMessageCounts ?? []) {
    summaryCounts[reader.channelsById.get(id).topic] = Number(n);
  }
  const readCounts = {};
  let lastLogTime = -1n;
  let ordered = true;
  for await (const m of reader.readMessages()) {
    const topic = reader.channelsById.get(m.channelId).topic;
    readCounts[topic] = (readCounts[topic] ?? 0) + 1;
    if (m.logTime < lastLogTime) ordered = false;
    lastLogTime = m.logTime;
  }
  return {
    library: reader.header.library,
    schemas,
    channels,
    chunks: reader.chunkIndexes.length,
    message_count: Number(reader.statistics?.messageCount ?? -1n),
    summary_counts: summaryCounts,
    read_counts: readCounts,
    log_time_ordered: ordered,
  };
}

const out = { stream: streamRead(data) };
if (truncate === undefined) out.indexed = await indexedRead(data);
console.log(JSON.stringify(out, null, 1));
