// Checks that a Foxglove layout shows what pernav's episode logs hold: every
// topic a panel names is a channel of the logs, with a schema that panel can
// draw; every Plot path resolves to a number in a message of its topic; the
// 3D panel's frame is a frame of the logged transforms; the mosaic tree and
// configById name the same panels. Each log is checked by itself: a layout
// must show every episode log, not only their union. Read with the official
// @mcap/core reader.
//
//   node layout.mjs LAYOUT.json LOG.mcap...   exit 0 when every check holds, 1 otherwise (each failure printed)
import { McapIndexedReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";
import fs from "node:fs/promises";

// The schemas each panel kind draws (Foxglove recognises its own by exact name).
const DRAWABLE = {
  "3D": ["foxglove.SceneUpdate", "foxglove.PoseInFrame", "foxglove.FrameTransform", "foxglove.FrameTransforms"],
  Image: ["foxglove.RawImage", "foxglove.CompressedImage"],
};

// What the layout refers to: {panel, topic, field (a path inside the message, or null), schemas}.
function references(layout) {
  const refs = [];
  for (const [id, config] of Object.entries(layout.configById ?? {})) {
    const kind = id.split("!")[0];
    if (kind === "3D") {
      for (const topic of Object.keys(config.topics ?? {})) refs.push({ panel: id, topic, field: null, schemas: DRAWABLE["3D"] });
    } else if (kind === "Image") {
      refs.push({ panel: id, topic: config.imageMode?.imageTopic, field: null, schemas: DRAWABLE.Image });
    } else if (kind === "Plot") {
      for (const p of config.paths ?? []) {
        const dot = p.value.indexOf(".");
        refs.push({ panel: id, topic: p.value.slice(0, dot), field: p.value.slice(dot + 1), schemas: null });
      }
    } else if (kind === "RawMessages") {
      refs.push({ panel: id, topic: config.topicPath, field: null, schemas: null });
    }
  }
  return refs;
}

function panelsInTree(node, out = []) {
  if (typeof node === "string") out.push(node);
  else if (node && typeof node === "object") {
    panelsInTree(node.first, out);
    panelsInTree(node.second, out);
  }
  return out;
}

// topic -> {schema, its first decoded messages}; frames named by the transforms.
async function readLog(file, decompressHandlers) {
  const topics = new Map();
  const frames = new Set();
  const handle = await fs.open(file, "r");
  try {
    const reader = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(handle), decompressHandlers });
    for (const channel of reader.channelsById.values()) {
      topics.set(channel.topic, { schema: reader.schemasById.get(channel.schemaId)?.name ?? "", messages: [] });
    }
    const decoder = new TextDecoder();
    for await (const message of reader.readMessages()) {
      const entry = topics.get(reader.channelsById.get(message.channelId).topic);
      const json = JSON.parse(decoder.decode(message.data));
      if (entry.messages.length < 3) entry.messages.push(json);
      if (json.parent_frame_id) frames.add(json.parent_frame_id);
      if (json.child_frame_id) frames.add(json.child_frame_id);
    }
  } finally {
    await handle.close();
  }
  return { topics, frames };
}

// What of the layout one log does not hold.
function logProblems(layout, refs, { topics, frames }) {
  const problems = [];
  for (const [id, config] of Object.entries(layout.configById ?? {})) {
    if (id.startsWith("3D!") && config.followTf && !frames.has(config.followTf)) {
      problems.push(`${id}: frame '${config.followTf}' is in no logged transform (frames: ${[...frames].join(", ")})`);
    }
  }
  for (const ref of refs) {
    const where = `${ref.panel}: ${ref.topic}${ref.field ? "." + ref.field : ""}`;
    const entry = topics.get(ref.topic);
    if (!entry) {
      problems.push(`${where}: no such topic in the log`);
      continue;
    }
    if (ref.schemas && !ref.schemas.includes(entry.schema)) problems.push(`${where}: schema ${entry.schema} is not one the panel draws`);
    if (!ref.field) continue;
    if (entry.messages.length === 0) problems.push(`${where}: the topic has no messages`);
    for (const message of entry.messages) {
      const value = resolve(message, ref.field);
      if (typeof value !== "number") problems.push(`${where}: not a number in a message (${JSON.stringify(value)})`);
    }
  }
  return problems;
}

function resolve(message, field) {
  let value = message;
  for (const part of field.split(".")) {
    if (value === null || typeof value !== "object" || !(part in value)) return undefined;
    value = value[part];
  }
  return value;
}

async function main() {
  const [layoutFile, ...logs] = process.argv.slice(2);
  if (!layoutFile || logs.length === 0) {
    console.error("usage: node layout.mjs LAYOUT.json LOG.mcap...");
    process.exit(2);
  }
  const layout = JSON.parse(await fs.readFile(layoutFile, "utf8"));
  const failures = [];
  const inTree = new Set(panelsInTree(layout.layout));
  for (const id of Object.keys(layout.configById ?? {})) if (!inTree.has(id)) failures.push(`${id}: configured but not in the layout tree`);
  for (const id of inTree) if (!(id in (layout.configById ?? {}))) failures.push(`${id}: in the layout tree but not configured`);
  const refs = references(layout);
  const decompressHandlers = await loadDecompressHandlers();
  for (const log of logs) {
    for (const problem of logProblems(layout, refs, await readLog(log, decompressHandlers))) failures.push(`${log}: ${problem}`);
  }
  for (const f of failures) console.error(`${layoutFile}: ${f}`);
  console.log(`${layoutFile}: ${refs.length} references, ${inTree.size} panels, ${logs.length} logs: ${failures.length} problems`);
  process.exit(failures.length === 0 ? 0 : 1);
}

await main();
