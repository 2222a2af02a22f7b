// Reads an MCAP file with Foxglove's own TypeScript reader (@mcap/core), twice: once through the
// index (footer, summary, chunk indexes, message indexes) as Foxglove does when it opens a file,
// and once as a full linear pass (McapStreamReader, which checks every chunk CRC). It cross-checks
// the two and prints one JSON object on stdout:
//   {"profile", "library", "channels": [{"id", "topic", "messageEncoding", "schemaName",
//    "schemaEncoding", "count"}], "messageCount", "timeOrdered", "startTime", "endTime",
//    "jsonValid", "chunkCount", "errors": [...]}
// Times are strings of nanoseconds (they exceed 2^53). Exit status: 0 when errors is empty,
// 1 when the file was read but something disagreed, 2 on bad usage.
// Usage: node check.mjs FILE.mcap
import { crc32 } from "@foxglove/crc";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { readFile } from "node:fs/promises";

const errors = [];
const fail = (what, e) => errors.push(`${what}: ${e instanceof Error ? e.message : String(e)}`);

if (process.argv.length !== 3) {
  console.error("usage: node check.mjs FILE.mcap");
  process.exit(2);
}
const path = process.argv[2];

const result = {
  profile: null,
  library: null,
  channels: [],
  messageCount: 0,
  timeOrdered: false,
  startTime: null,
  endTime: null,
  jsonValid: false,
  chunkCount: 0,
  errors,
};

function print() {
  process.stdout.write(`${JSON.stringify(result)}\n`);
}

let bytes;
try {
  bytes = new Uint8Array(await readFile(path));
} catch (e) {
  fail("read file", e);
  print();
  process.exit(1);
}

const decoder = new TextDecoder("utf-8", { fatal: true });
const isJsonChannel = (channel) => channel.messageEncoding === "json";
const parsesAsJson = (data) => {
  try {
    JSON.parse(decoder.decode(data));
    return true;
  } catch {
    return false;
  }
};

// ---- Linear pass: every record in file order, chunk CRCs validated by the reader.
const linear = {
  channels: new Map(),
  counts: new Map(),
  logTimes: [],
  chunks: [],
  dataEnd: null,
  dataEndOffset: null,
  jsonValid: true,
  header: null,
};
try {
  const reader = new McapStreamReader({ includeChunks: true, validateCrcs: true });
  reader.append(bytes);
  let chunk = null;
  const closeChunk = () => {
    if (chunk) linear.chunks.push(chunk);
    chunk = null;
  };
  for (let record; (record = reader.nextRecord()); ) {
    switch (record.type) {
      case "Header":
        linear.header = record;
        break;
      case "Channel":
        linear.channels.set(record.id, record);
        break;
      case "Chunk":
        closeChunk();
        chunk = { record, min: null, max: null, count: 0 };
        break;
      case "Message": {
        const t = record.logTime;
        linear.logTimes.push(t);
        linear.counts.set(record.channelId, (linear.counts.get(record.channelId) ?? 0) + 1);
        const channel = linear.channels.get(record.channelId);
        if (channel && isJsonChannel(channel) && !parsesAsJson(record.data)) {
          linear.jsonValid = false;
          fail("linear", `message on ${channel.topic} (log time ${t}) is not valid JSON`);
        }
        if (chunk) {
          chunk.count += 1;
          chunk.min = chunk.min === null || t < chunk.min ? t : chunk.min;
          chunk.max = chunk.max === null || t > chunk.max ? t : chunk.max;
        } else {
          fail("linear", `message at log time ${t} outside a chunk in an indexed file`);
        }
        break;
      }
      case "MessageIndex":
        closeChunk();
        break;
      case "DataEnd":
        closeChunk();
        linear.dataEnd = record;
        break;
      default:
        // Schema records and the summary section need no per-record check here.
        break;
    }
  }
  closeChunk();
  if (!reader.done()) {
    fail("linear", `stream reader did not reach the end of the file (${reader.bytesRemaining()} bytes left)`);
  }
  for (const c of linear.chunks) {
    const r = c.record;
    const wantStart = c.min ?? 0n;
    const wantEnd = c.max ?? 0n;
    if (r.messageStartTime !== wantStart || r.messageEndTime !== wantEnd) {
      fail(
        "linear",
        `chunk times [${r.messageStartTime}, ${r.messageEndTime}] but its messages span [${wantStart}, ${wantEnd}]`,
      );
    }
  }
} catch (e) {
  fail("linear", e);
}

// ---- Indexed pass: what Foxglove does when it opens a file.
try {
  const readable = {
    size: async () => BigInt(bytes.byteLength),
    read: async (offset, length) => {
      const end = offset + length;
      if (offset < 0n || end > BigInt(bytes.byteLength)) {
        throw new Error(`read [${offset}, ${end}) past the end of the file (${bytes.byteLength} bytes)`);
      }
      return bytes.subarray(Number(offset), Number(end));
    },
  };
  const reader = await McapIndexedReader.Initialize({ readable });
  result.profile = reader.header.profile;
  result.library = reader.header.library;
  result.chunkCount = reader.chunkIndexes.length;

  // The data section CRC: the stream reader hands over the value, the indexed reader the offset.
  if (linear.dataEnd && linear.dataEnd.dataSectionCrc !== 0) {
    const crc = crc32(bytes.subarray(0, Number(reader.dataEndOffset)));
    if (crc !== linear.dataEnd.dataSectionCrc) {
      fail("indexed", `data section CRC ${crc} but DataEnd says ${linear.dataEnd.dataSectionCrc}`);
    }
  }

  const counts = new Map();
  const logTimes = [];
  let ordered = true;
  let jsonValid = true;
  let previous = null;
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    const t = message.logTime;
    if (previous !== null && t < previous) ordered = false;
    previous = t;
    logTimes.push(t);
    counts.set(message.channelId, (counts.get(message.channelId) ?? 0) + 1);
    const channel = reader.channelsById.get(message.channelId);
    if (!channel) {
      fail("indexed", `message on channel ${message.channelId}, which the summary lacks`);
    } else if (isJsonChannel(channel) && !parsesAsJson(message.data)) {
      jsonValid = false;
      fail("indexed", `message on ${channel.topic} (log time ${t}) is not valid JSON`);
    }
  }
  result.timeOrdered = ordered;
  result.jsonValid = jsonValid && linear.jsonValid;
  result.messageCount = logTimes.length;

  const stats = reader.statistics;
  if (!stats) {
    fail("indexed", "no Statistics record in the summary");
  } else {
    result.startTime = stats.messageStartTime.toString();
    result.endTime = stats.messageEndTime.toString();
    if (stats.messageCount !== BigInt(logTimes.length)) {
      fail("indexed", `statistics say ${stats.messageCount} messages, the index yields ${logTimes.length}`);
    }
    if (stats.chunkCount !== reader.chunkIndexes.length) {
      fail("indexed", `statistics say ${stats.chunkCount} chunks, the summary indexes ${reader.chunkIndexes.length}`);
    }
    if (stats.channelCount !== reader.channelsById.size) {
      fail("indexed", `statistics say ${stats.channelCount} channels, the summary has ${reader.channelsById.size}`);
    }
    if (logTimes.length > 0) {
      const sorted = [...logTimes].sort((a, b) => (a < b ? -1 : a > b ? 1 : 0));
      if (sorted[0] !== stats.messageStartTime || sorted[sorted.length - 1] !== stats.messageEndTime) {
        fail(
          "indexed",
          `statistics span [${stats.messageStartTime}, ${stats.messageEndTime}], messages [${sorted[0]}, ${sorted[sorted.length - 1]}]`,
        );
      }
    }
    for (const [id, n] of stats.channelMessageCounts) {
      if ((counts.get(id) ?? 0) !== Number(n)) {
        fail("indexed", `statistics say channel ${id} has ${n} messages, the index yields ${counts.get(id) ?? 0}`);
      }
    }
  }

  // A scrub: a time window in the middle must yield exactly the messages a linear pass has there.
  if (logTimes.length > 2) {
    const sorted = [...logTimes].sort((a, b) => (a < b ? -1 : a > b ? 1 : 0));
    const startTime = sorted[Math.floor(sorted.length / 3)];
    const endTime = sorted[Math.floor((2 * sorted.length) / 3)];
    let inWindow = 0;
    for await (const message of reader.readMessages({ startTime, endTime })) {
      if (message.logTime < startTime || message.logTime > endTime) {
        fail("indexed", `window [${startTime}, ${endTime}] yielded a message at ${message.logTime}`);
      }
      inWindow += 1;
    }
    const expected = linear.logTimes.filter((t) => t >= startTime && t <= endTime).length;
    if (inWindow !== expected) {
      fail("indexed", `window [${startTime}, ${endTime}] yielded ${inWindow} messages, a linear pass has ${expected}`);
    }
  }

  // The chunk indexes against the chunks the linear pass found.
  if (reader.chunkIndexes.length !== linear.chunks.length) {
    fail("indexed", `${reader.chunkIndexes.length} chunk indexes for ${linear.chunks.length} chunks`);
  } else {
    const byOffset = [...reader.chunkIndexes].sort((a, b) =>
      a.chunkStartOffset < b.chunkStartOffset ? -1 : 1,
    );
    byOffset.forEach((index, i) => {
      const chunk = linear.chunks[i].record;
      if (index.messageStartTime !== chunk.messageStartTime || index.messageEndTime !== chunk.messageEndTime) {
        fail("indexed", `chunk index ${i} times differ from its chunk's`);
      }
      if (index.uncompressedSize !== chunk.uncompressedSize || index.compression !== chunk.compression) {
        fail("indexed", `chunk index ${i} size or compression differs from its chunk's`);
      }
    });
  }

  for (const [id, channel] of [...reader.channelsById].sort((a, b) => a[0] - b[0])) {
    const schema = channel.schemaId === 0 ? undefined : reader.schemasById.get(channel.schemaId);
    if (channel.schemaId !== 0 && !schema) {
      fail("indexed", `channel ${id} names schema ${channel.schemaId}, which the summary lacks`);
    }
    const linearCount = linear.counts.get(id) ?? 0;
    if ((counts.get(id) ?? 0) !== linearCount) {
      fail("indexed", `channel ${id}: the index yields ${counts.get(id) ?? 0} messages, a linear pass ${linearCount}`);
    }
    result.channels.push({
      id,
      topic: channel.topic,
      messageEncoding: channel.messageEncoding,
      schemaName: schema ? schema.name : "",
      schemaEncoding: schema ? schema.encoding : "",
      count: counts.get(id) ?? 0,
    });
  }
  if (linear.logTimes.length !== logTimes.length) {
    fail("indexed", `the index yields ${logTimes.length} messages, a linear pass ${linear.logTimes.length}`);
  }
} catch (e) {
  fail("indexed", e);
}

print();
process.exit(errors.length === 0 ? 0 : 1);
