// Checks MCAP files written by pernav_logs with the official TypeScript
// implementation: McapIndexedReader and McapStreamReader with CRC validation,
// the data-section CRC by hand (neither reader checks it), message counts per
// topic against the sidecar `<file>.expect.json` the C++ test wrote, and every
// JSON message against its schema (@foxglove/schemas for foxglove.*, the
// file's own Schema record for ours).
//
//   node check.mjs <file.mcap | directory>...            exit 0 when every file passes
//   node check.mjs --expect-fail <file.mcap | dir>...   exit 0 when every file FAILS a check
//
// A file fails a check only by a detection (see `detection` below): one of this
// script's checks (CheckError), or an Error the official readers or
// decompressors raise on malformed input. Any other exception (a TypeError, a
// ReferenceError, a SyntaxError, a missing sidecar) is a bug or a broken setup:
// it exits 2 in either mode, so --expect-fail cannot mistake it for a detection.
import { crc32 } from "@foxglove/crc";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";
import Ajv from "ajv";
import fs from "node:fs/promises";
import { createRequire } from "node:module";
import path from "node:path";

const foxgloveSchemas = createRequire(import.meta.url)("@foxglove/schemas/jsonschema");

const FOOTER_RECORD = 1 + 8 + 20;
const DATA_END_RECORD = 1 + 8 + 4;

class CheckError extends Error {}
function check(cond, what) {
  if (!cond) throw new CheckError(what);
}

// The kind of detection `error` is, or undefined when it is none: "check" for
// this script's checks; "@mcap" or "decompression" for a plain Error (not a
// TypeError, RangeError... which are programming errors) thrown from inside
// @mcap/* (parse, CRC, index errors) or @foxglove/wasm-* (corrupt chunk data).
function detection(error) {
  if (error instanceof CheckError) return "check";
  if (!(error instanceof Error) || Object.getPrototypeOf(error) !== Error.prototype) return undefined;
  const frame = (error.stack ?? "").split("\n").find((line) => /^\s+at /.test(line)) ?? "";
  if (/node_modules[\\/]@mcap[\\/]/.test(frame)) return "@mcap";
  if (/node_modules[\\/]@foxglove[\\/]wasm-/.test(frame)) return "decompression";
  return undefined;
}

function isProgrammingError(error) {
  return [TypeError, ReferenceError, RangeError, SyntaxError, EvalError, URIError].some((type) => error instanceof type);
}

// JSON held by the file: malformed JSON there is a failed check, not a bug here.
function parseJsonIn(text, what) {
  try {
    return JSON.parse(text);
  } catch (error) {
    throw new CheckError(`${what} is not JSON: ${error.message}`);
  }
}

async function listFiles(args) {
  const files = [];
  for (const arg of args) {
    const st = await fs.stat(arg);
    if (st.isDirectory()) {
      for (const name of (await fs.readdir(arg)).sort()) {
        if (name.endsWith(".mcap")) files.push(path.join(arg, name));
      }
    } else {
      files.push(arg);
    }
  }
  return files;
}

function dataSectionCrc(bytes) {
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  check(bytes.byteLength >= 8 + FOOTER_RECORD + 8, "file too short");
  const footerAt = bytes.byteLength - 8 - FOOTER_RECORD;
  check(view.getUint8(footerAt) === 0x02, "no Footer before the closing magic");
  const summaryStart = view.getBigUint64(footerAt + 9, true);
  const dataEndAt = summaryStart !== 0n ? Number(summaryStart) - DATA_END_RECORD : footerAt - DATA_END_RECORD;
  check(dataEndAt >= 8 && dataEndAt + DATA_END_RECORD <= footerAt, `summary_start ${summaryStart} out of range`);
  check(view.getUint8(dataEndAt) === 0x0f && view.getBigUint64(dataEndAt + 1, true) === 4n,
    `no DataEnd record at byte ${dataEndAt}`);
  const stored = view.getUint32(dataEndAt + 9, true);
  check(stored !== 0, "data_section_crc is 0 (not computed)");
  const computed = crc32(bytes.subarray(0, dataEndAt));
  check(computed === stored, `data_section_crc mismatch: stored ${stored}, computed ${computed}`);
}

function makeValidators(ajv, schemasById, channelsById) {
  const byChannel = new Map();
  for (const [id, channel] of channelsById) {
    const schema = schemasById.get(channel.schemaId);
    if (!schema || schema.encoding !== "jsonschema" || channel.messageEncoding !== "json") continue;
    let jsonSchema;
    if (schema.name.startsWith("foxglove.")) {
      jsonSchema = foxgloveSchemas[schema.name.slice("foxglove.".length)];
      check(jsonSchema !== undefined, `@foxglove/schemas has no ${schema.name}`);
      byChannel.set(id, { name: schema.name, validate: ajv.compile(jsonSchema) });
    } else {
      // The file's own schema: one that is not JSON or does not compile is the file's fault.
      jsonSchema = parseJsonIn(new TextDecoder().decode(schema.data), `schema ${schema.name}`);
      let validate;
      try {
        validate = ajv.compile(jsonSchema);
      } catch (error) {
        if (isProgrammingError(error)) throw error;
        throw new CheckError(`schema ${schema.name} does not compile: ${error.message}`);
      }
      byChannel.set(id, { name: schema.name, validate });
    }
  }
  return byChannel;
}

async function checkFile(file, decompressHandlers) {
  const expected = JSON.parse(await fs.readFile(file.replace(/\.mcap$/, ".expect.json"), "utf8"));
  const bytes = new Uint8Array(await fs.readFile(file));

  // Indexed: summary CRC (Initialize), chunk CRCs and index consistency (readMessages).
  const handle = await fs.open(file, "r");
  const indexedCounts = {};
  const validated = {};
  try {
    const reader = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(handle), decompressHandlers });
    const ajv = new Ajv({ strict: false, allErrors: true });
    const validators = makeValidators(ajv, reader.schemasById, reader.channelsById);
    const decoder = new TextDecoder();
    let lastTime = -1n;
    for await (const message of reader.readMessages({ validateCrcs: true })) {
      check(message.logTime >= lastTime, "indexed reader returned messages out of log-time order");
      lastTime = message.logTime;
      const channel = reader.channelsById.get(message.channelId);
      indexedCounts[channel.topic] = (indexedCounts[channel.topic] ?? 0) + 1;
      const v = validators.get(message.channelId);
      if (v) {
        const value = parseJsonIn(decoder.decode(message.data), `${channel.topic} message at ${message.logTime}`);
        check(v.validate(value), `${channel.topic} message at ${message.logTime} fails ${v.name}: ` +
          ajv.errorsText(v.validate.errors));
        validated[v.name] = (validated[v.name] ?? 0) + 1;
      }
    }
  } finally {
    await handle.close();
  }

  // Streamed: every record, chunk CRCs, magic at both ends.
  const stream = new McapStreamReader({ validateCrcs: true, decompressHandlers });
  stream.append(bytes);
  const topics = new Map();
  const streamedCounts = {};
  for (let record; (record = stream.nextRecord()); ) {
    if (record.type === "Channel") topics.set(record.id, record.topic);
    if (record.type === "Message") {
      const topic = topics.get(record.channelId);
      streamedCounts[topic] = (streamedCounts[topic] ?? 0) + 1;
    }
  }
  check(stream.done(), "stream reader did not reach the end of the file");
  dataSectionCrc(bytes);

  const want = JSON.stringify(Object.entries(expected.message_counts).sort());
  check(JSON.stringify(Object.entries(indexedCounts).sort()) === want,
    `indexed message counts ${JSON.stringify(indexedCounts)} != expected ${JSON.stringify(expected.message_counts)}`);
  check(JSON.stringify(Object.entries(streamedCounts).sort()) === want,
    `streamed message counts ${JSON.stringify(streamedCounts)} != expected ${JSON.stringify(expected.message_counts)}`);
  for (const name of expected.validated_schemas ?? []) {
    check((validated[name] ?? 0) > 0, `no message was validated against ${name}`);
  }
  return { indexedCounts, validated };
}

async function main() {
  let args = process.argv.slice(2);
  const expectFail = args[0] === "--expect-fail";
  if (expectFail) args = args.slice(1);
  if (args.length === 0) {
    console.error("usage: node check.mjs [--expect-fail] <file.mcap | dir>...");
    process.exit(2);
  }
  const files = await listFiles(args);
  if (files.length === 0) {
    console.error(`no .mcap files in ${args.join(" ")}`);
    process.exit(2);
  }
  const decompressHandlers = await loadDecompressHandlers();
  let bad = 0;
  for (const file of files) {
    try {
      const { indexedCounts, validated } = await checkFile(file, decompressHandlers);
      const n = Object.values(indexedCounts).reduce((a, b) => a + b, 0);
      console.log(`ok    ${file}: ${n} messages, validated ${JSON.stringify(validated)}`);
      if (expectFail) bad++;
    } catch (error) {
      // Only a detection is a failed check; anything else (a missing sidecar,
      // a bug here) is not the failure --expect-fail wants, nor a file's fault.
      const kind = detection(error);
      if (kind === undefined) {
        console.error(`error ${file}: not a detection: ${error?.stack ?? error}`);
        process.exit(2);
      }
      console.log(`FAIL  ${file}: [${kind}] ${error.message}`);
      if (!expectFail) bad++;
    }
  }
  if (bad > 0) {
    console.log(expectFail ? `${bad} file(s) passed but were expected to fail` : `${bad} file(s) failed`);
    process.exit(1);
  }
}

await main();
