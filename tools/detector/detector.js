#!/usr/bin/env node
'use strict';
// mnemo's model runner: services/detector starts it and speaks to it over stdin and stdout.
//
// stdin:  frames, each a 16-byte header (u32 little-endian: payload bytes, width, height, frame
//         id) and the payload: width*height*3 bytes of row-major RGB.
// stdout: one JSON line per frame, in order:
//           {"id":7,"ms":131.2,"detections":[{"box":[x1,y1,x2,y2],"label":"chair","score":0.61,"coco_id":62}]}
//         box in pixels of the frame, x2 and y2 exclusive. Before the first frame, once the model
//         is loaded and has run once: {"ready":true,"model":...,"input":512,"startup_ms":...}.
//         A model that cannot be loaded: {"error":"<file>: <why>"} and exit 1. A malformed header:
//         {"id":..,"error":...} and exit 2 (the stream cannot be resynchronised).
// stderr: diagnostics.
// Options: --model=FILE (a TF.js CenterNet; default: @vladmandic/human's) --min-score=0.3
//          --iou=0.4 --max-det=20 --letterbox
const cn = require('./centernet');

const opt = { model: cn.DEFAULT_MODEL, minScore: 0.3, iou: 0.4, maxDet: 20, letterbox: false };
const out = (obj) => process.stdout.write(JSON.stringify(obj) + '\n');
for (const a of process.argv.slice(2)) {
  const eq = a.indexOf('=');
  const k = a.slice(2, eq < 0 ? undefined : eq); const v = eq < 0 ? '' : a.slice(eq + 1);
  if (k === 'model') opt.model = v;
  else if (k === 'min-score') opt.minScore = +v;
  else if (k === 'iou') opt.iou = +v;
  else if (k === 'max-det') opt.maxDet = +v;
  else if (k === 'letterbox') opt.letterbox = true;
  else { out({ error: `unknown option ${a}` }); process.exit(2); }
}
const HEADER = 16;
const MAX_PIXELS = 4096 * 4096;

(async () => {
  const t0 = process.hrtime.bigint();
  let m;
  try {
    await cn.initBackend();
    m = await cn.loadModel(opt.model);
    await cn.detect(m, new Uint8Array(64 * 48 * 3), 64, 48, opt);  // the first run compiles the kernels
  } catch (e) {
    out({ error: String((e && e.message) || e) });
    process.exit(1);
  }
  out({ ready: true, model: 'centernet-mobilenetv3-coco80', file: m.path, input: m.inSize,
    startup_ms: Math.round(Number(process.hrtime.bigint() - t0) / 1e6) });

  let chunks = []; let have = 0; let ended = false; let busy = false;
  const take = (n) => {
    const buf = chunks.length === 1 ? chunks[0] : Buffer.concat(chunks, have);
    const res = buf.subarray(0, n);
    chunks = buf.length > n ? [buf.subarray(n)] : [];
    have -= n;
    return res;
  };
  const header = () => {
    if (have < HEADER) return null;
    if (chunks[0].length < HEADER) chunks = [Buffer.concat(chunks, have)];
    const h = chunks[0];
    return { len: h.readUInt32LE(0), w: h.readUInt32LE(4), h: h.readUInt32LE(8), id: h.readUInt32LE(12) };
  };
  const pump = async () => {
    if (busy) return;
    busy = true;
    for (;;) {
      const hd = header();
      if (!hd) break;
      if (hd.w === 0 || hd.h === 0 || hd.w * hd.h > MAX_PIXELS || hd.len !== hd.w * hd.h * 3) {
        out({ id: hd.id, error: `bad frame header: ${hd.len} bytes for ${hd.w}x${hd.h}` });
        process.exit(2);
      }
      if (have < HEADER + hd.len) break;
      take(HEADER);
      const rgb = take(hd.len);
      const s = process.hrtime.bigint();
      let res;
      try {
        res = { id: hd.id, detections: await cn.detect(m, rgb, hd.w, hd.h, opt) };
      } catch (e) {
        res = { id: hd.id, error: String((e && e.message) || e) };
      }
      res.ms = Number(process.hrtime.bigint() - s) / 1e6;
      out(res);
    }
    busy = false;
    if (ended) process.stdout.write('', () => process.exit(0));
  };
  process.stdin.on('data', (c) => { chunks.push(c); have += c.length; pump(); });
  process.stdin.on('end', () => { ended = true; if (!busy) process.stdout.write('', () => process.exit(0)); });
  process.stdin.resume();
})();
